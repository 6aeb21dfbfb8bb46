# Command-line programs around the pipeline.
add_executable(mlm_evaluate_maps evaluate_maps.cpp)
target_link_libraries(mlm_evaluate_maps PRIVATE mlm_sim_core mlm_common yaml-cpp)
mlm_target_options(mlm_evaluate_maps)
