# base_station_core: ROS-free merging and export; base_station_node wires it to topics and tf.
add_library(mlm_base_station_core
  src/level_registry.cpp
  src/grid_merger.cpp
  src/json_writer.cpp
  src/base_station.cpp
  src/base_station_state.cpp
  src/run_report.cpp
  src/robot_alignment.cpp
  src/figures.cpp
  src/scan_observation.cpp
  src/scan_relocalizer.cpp
  src/robot_localizer.cpp
  src/ramp_goals.cpp
  src/node_config.cpp)
target_include_directories(mlm_base_station_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# OpenCV only for the PNG figures, inside figures.cpp.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
target_include_directories(mlm_base_station_core SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mlm_base_station_core PUBLIC mlm_common mlm_link mlm_mcl mlm_follower_core
                      mlm_correlative_matcher mlm_map_alignment
                      PRIVATE ${OpenCV_LIBS})
mlm_target_options(mlm_base_station_core)

mlm_add_gtest(grid_merger_test mlm_base_station_core)
mlm_add_gtest(base_station_test mlm_base_station_core yaml-cpp)
mlm_add_gtest(run_report_test mlm_base_station_core yaml-cpp)
mlm_add_gtest(figures_test mlm_base_station_core ${OpenCV_LIBS})
mlm_add_gtest(ramp_goals_test mlm_base_station_core)
target_include_directories(figures_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

add_executable(base_station_node src/base_station_node.cpp src/robot_localization_ros.cpp)
target_link_libraries(base_station_node PRIVATE mlm_base_station_core mlm_follower_ros mlm_ros_common mlm_link_ros)
mlm_target_options(base_station_node)
include(cmake/map_alignment.cmake)
include(cmake/mcl.cmake)
mlm_add_gtest(robot_localizer_test mlm_base_station_core yaml-cpp)
