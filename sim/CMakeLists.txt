# mlm_sim_core: the ROS-free simulator: world files, mesh and ray casting, 2D LiDAR, odometry
# and IMU noise, robots driving their routes.
add_library(mlm_sim_core
  src/geometry2d.cpp
  src/world.cpp
  src/world_checks.cpp
  src/mesh.cpp
  src/ray_caster.cpp
  src/bvh_ray_caster.cpp
  src/embree_ray_caster.cpp
  src/segment_distance.cpp
  src/lidar2d.cpp
  src/lidar3d.cpp
  src/camera.cpp
  src/camera_config.cpp
  src/camera_shading.cpp
  src/random_world.cpp
  src/noise.cpp
  src/robot_motion.cpp
  src/simulator.cpp
  src/link_model.cpp
  src/node_config.cpp)
target_include_directories(mlm_sim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(embree 3 REQUIRED)
target_link_libraries(mlm_sim_core PUBLIC mlm_common Eigen3::Eigen PRIVATE yaml-cpp embree)
mlm_target_options(mlm_sim_core)

mlm_add_gtest(world_test mlm_sim_core)
mlm_add_gtest(ray_caster_test mlm_sim_core)
mlm_add_gtest(lidar2d_test mlm_sim_core)
mlm_add_gtest(lidar3d_test mlm_sim_core)
mlm_add_gtest(camera_test mlm_sim_core)
mlm_add_gtest(random_world_test mlm_sim_core)
mlm_add_gtest(noise_test mlm_sim_core)
mlm_add_gtest(simulator_test mlm_sim_core)
mlm_add_gtest(link_model_test mlm_sim_core)

# The ROS node (sim_node) is added below.
add_library(mlm_sim_ros src/ros_conversions.cpp)
target_include_directories(mlm_sim_ros PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mlm_sim_ros PUBLIC mlm_sim_core mlm_ros_common)
mlm_target_options(mlm_sim_ros)
mlm_add_gtest(sim_ros_conversions_test mlm_sim_ros)

add_executable(sim_node src/sim_node.cpp)
target_link_libraries(sim_node PRIVATE mlm_sim_ros)
mlm_target_options(sim_node)
