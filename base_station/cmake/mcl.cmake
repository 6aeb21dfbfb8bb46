# mlm_mcl: level-aware Monte Carlo localization (likelihood field, odometry motion model, KLD,
# augmented MCL, ramps between levels, the ramps robots drove). ROS-free; PIC so that shared node libraries can link it.
add_library(mlm_mcl STATIC
  src/likelihood_field.cpp
  src/level_layout.cpp
  src/monte_carlo_localizer.cpp
  src/monte_carlo_localizer_filter.cpp
  src/monte_carlo_localizer_state.cpp
  src/traversed_ramps.cpp)
set_target_properties(mlm_mcl PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(mlm_mcl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_mcl PUBLIC mlm_common PRIVATE yaml-cpp)
mlm_target_options(mlm_mcl)

mlm_add_gtest(likelihood_field_test mlm_mcl)
mlm_add_gtest(level_layout_test mlm_mcl)
mlm_add_gtest(monte_carlo_localizer_test mlm_mcl)
mlm_add_gtest(mcl_levels_test mlm_mcl)
mlm_add_gtest(traversed_ramps_test mlm_mcl)

# Mcl/ours: one full update (500, 2000, 10000 particles, 60 beams); MclMapUpdate/ours:
# setLevelMap on 400x300 and 1000x1000 grids; TraversedRamps/ours: one robot position.
add_executable(mcl_bench ${PROJECT_SOURCE_DIR}/bench/mcl_bench.cpp)
target_link_libraries(mcl_bench PRIVATE mlm_mcl benchmark::benchmark)
target_include_directories(mcl_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # wall_segments.hpp
target_compile_definitions(mcl_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(mcl_bench)
