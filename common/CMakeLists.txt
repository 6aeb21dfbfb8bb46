# mlm_common: value types, occupancy grid, map_server io, trajectories, metrics, config loading.
add_library(mlm_common
  src/occupancy_grid.cpp
  src/map_io.cpp
  src/pgm.cpp
  src/trajectory.cpp
  src/metrics.cpp
  src/config.cpp)
target_include_directories(mlm_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_common PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)
mlm_target_options(mlm_common)

mlm_add_gtest(occupancy_grid_test mlm_common)
mlm_add_gtest(map_io_test mlm_common)
mlm_add_gtest(trajectory_test mlm_common)
mlm_add_gtest(metrics_test mlm_common)
mlm_add_gtest(config_test mlm_common yaml-cpp)

# mlm_link: what crosses the robot -> base station link: grid increments (zlib) and
# store-and-forward (sequence numbers, acknowledgements, an on-disk queue, duplicate discarding),
# and the checkpoint files and journals that let a node resume after a crash.
find_package(ZLIB REQUIRED)
add_library(mlm_link src/grid_delta.cpp src/store_forward.cpp src/link_config.cpp
            src/checkpoint_file.cpp src/checkpoint_config.cpp)
target_include_directories(mlm_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_link PUBLIC mlm_common PRIVATE ZLIB::ZLIB)
mlm_target_options(mlm_link)
mlm_add_gtest(grid_delta_test mlm_link)
mlm_add_gtest(store_forward_test mlm_link)
mlm_add_gtest(checkpoint_file_test mlm_link)

# mlm_ros_common: conversions between the core types and ROS messages, parameter loading.
add_library(mlm_ros_common ros/src/ros_conversions.cpp)
target_include_directories(mlm_ros_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/ros/include)
target_include_directories(mlm_ros_common SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(mlm_ros_common PUBLIC mlm_common ${catkin_LIBRARIES})
add_dependencies(mlm_ros_common ${PROJECT_NAME}_generate_messages_cpp)
mlm_target_options(mlm_ros_common)
mlm_add_gtest(ros_conversions_test mlm_ros_common)

# mlm_link_ros: mlm_link on ROS topics (LinkSender for robots, LinkReceiver for the base station).
add_library(mlm_link_ros ros/src/link_ros.cpp ros/src/input_journal.cpp ros/src/node_checkpoint.cpp)
target_link_libraries(mlm_link_ros PUBLIC mlm_ros_common mlm_link)
add_dependencies(mlm_link_ros ${PROJECT_NAME}_generate_messages_cpp)
mlm_target_options(mlm_link_ros)
mlm_add_gtest(input_journal_test mlm_link_ros)
