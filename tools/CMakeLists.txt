# Command-line programs around the pipeline.
add_executable(mlm_evaluate_maps evaluate_maps.cpp)
target_link_libraries(mlm_evaluate_maps PRIVATE mlm_sim_core mlm_common yaml-cpp)
mlm_target_options(mlm_evaluate_maps)

add_executable(mlm_follower_offline follower_offline.cpp)
target_link_libraries(mlm_follower_offline PRIVATE mlm_sim_core mlm_follower_core yaml-cpp)
target_compile_definitions(mlm_follower_offline PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(mlm_follower_offline)

add_executable(mlm_localize_offline localize_offline.cpp)
target_link_libraries(mlm_localize_offline PRIVATE mlm_base_station_core mlm_sim_core mlm_follower_core
                      yaml-cpp)
target_compile_definitions(mlm_localize_offline PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(mlm_localize_offline)
include(cmake/log_replay.cmake)

# The leader's pipeline on a simulated world without ROS, measured against ground truth.
add_executable(mlm_leader_offline leader_offline.cpp)
target_link_libraries(mlm_leader_offline PRIVATE mlm_leader_core mlm_leader_map_eval mlm_sim_core)
target_compile_definitions(mlm_leader_offline PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(mlm_leader_offline)

# The ramp detector's data and figures (models/ramp_detector.md).
add_executable(mlm_ramp_dataset ramp_dataset.cpp)
target_link_libraries(mlm_ramp_dataset PRIVATE mlm_leader_ramps mlm_sim_core)
mlm_target_options(mlm_ramp_dataset)

add_executable(mlm_ramp_eval ramp_eval.cpp)
target_link_libraries(mlm_ramp_eval PRIVATE mlm_leader_ramps mlm_sim_core mlm_follower_core opencv_core)
target_compile_definitions(mlm_ramp_eval PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
find_package(OpenCV 4 REQUIRED COMPONENTS core)
target_include_directories(mlm_ramp_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
mlm_target_options(mlm_ramp_eval)
