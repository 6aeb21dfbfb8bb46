# follower_core: ROS-free mapping of the follower; follower_node wires it to topics and tf.
add_library(mlm_follower_core
  src/scan_sync.cpp
  src/point_map.cpp
  src/scan_matcher.cpp
  src/grid_mapping.cpp
  src/follower_mapper.cpp
  src/follower_state.cpp
  src/node_config.cpp)
target_include_directories(mlm_follower_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_follower_core PUBLIC mlm_common mlm_link mlm_scan_filter mlm_navigation)
mlm_target_options(mlm_follower_core)

mlm_add_gtest(scan_sync_test mlm_follower_core)
mlm_add_gtest(follower_mapper_test mlm_follower_core)
mlm_add_gtest(scan_matcher_test mlm_follower_core yaml-cpp)

# mlm_follower_ros: sensor_msgs -> the core's scan and attitude, for the follower and the base
# station nodes.
add_library(mlm_follower_ros ros/src/sensor_conversions.cpp)
target_include_directories(mlm_follower_ros PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/ros/include)
target_link_libraries(mlm_follower_ros PUBLIC mlm_follower_core mlm_ros_common)
mlm_target_options(mlm_follower_ros)

add_executable(follower_node src/follower_node.cpp)
target_link_libraries(follower_node PRIVATE mlm_follower_core mlm_follower_ros mlm_ros_common mlm_link_ros)
mlm_target_options(follower_node)

# Separate libraries, each in its own file, so that CGAL and Ceres stay out of the core's TUs.
include(cmake/scan_filter.cmake)
include(cmake/pose_graph.cmake)
include(cmake/navigation.cmake)
include(cmake/correlative_matcher.cmake)
include(cmake/scan_graph.cmake)
