# navigation: the follower's ROS-free navigation core (cost map, frontiers, A*, pure pursuit,
# navigator), its unit test and its benchmark. Included from follower/CMakeLists.txt.
add_library(mlm_navigation STATIC
  src/cost_map.cpp
  src/frontiers.cpp
  src/grid_planner.cpp
  src/path_trace.cpp
  src/path_follower.cpp
  src/navigator.cpp
  src/navigation_state.cpp
  src/navigation_config.cpp)
target_include_directories(mlm_navigation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_navigation PUBLIC mlm_common)
# PIC: linked into the shared follower core library.
set_target_properties(mlm_navigation PROPERTIES POSITION_INDEPENDENT_CODE ON)
mlm_target_options(mlm_navigation)

mlm_add_gtest(navigation_test mlm_navigation)

# Families Frontiers/ours, AStar/ours (400x400 grids), CostMap/ours, CostField/ours.
add_executable(navigation_bench ${PROJECT_SOURCE_DIR}/bench/navigation_bench.cpp)
target_link_libraries(navigation_bench PRIVATE mlm_navigation benchmark::benchmark)
mlm_target_options(navigation_bench)
