# mlm_leader_odometry: the leader's 6-DoF LiDAR odometry (point-to-plane ICP against a voxel-hash
# local map) and its keyframe pose graph. Ceres is linked privately and included only by
# src/pose_graph_3d.cpp, so it stays out of every other translation unit.
find_package(Ceres REQUIRED)
add_library(mlm_leader_odometry STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src/local_map.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/point_to_plane_icp.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/lidar_odometry.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/lidar_odometry_config.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/loop_closure.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/odometry_state.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/pose_graph_3d.cpp)
target_include_directories(mlm_leader_odometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_leader_odometry PUBLIC mlm_common Eigen3::Eigen PRIVATE Ceres::ceres)
# PIC: the leader's shared libraries link it.
set_target_properties(mlm_leader_odometry PROPERTIES POSITION_INDEPENDENT_CODE ON)
mlm_target_options(mlm_leader_odometry)

mlm_add_gtest(pose_graph_3d_test mlm_leader_odometry)
# The acceptance runs drive the simulator (tests/leader_sim.hpp) for a few thousand scans.
mlm_add_gtest(lidar_odometry_test mlm_leader_odometry mlm_sim_core)
set_tests_properties(lidar_odometry_test PROPERTIES TIMEOUT 600)
# Checkpoint round trips of the local map, the pose graph and the odometry, in a box room.
mlm_add_gtest(lidar_odometry_state_test mlm_leader_odometry)

# LeaderOdometry/{ours,pcl_gicp,pcl_icp} on simulated leader scans and on KITTI. PCL's
# registration headers make this one slow translation unit; nothing else includes them.
find_package(PCL 1.10 REQUIRED COMPONENTS common kdtree search registration)
add_executable(leader_odometry_bench ${PROJECT_SOURCE_DIR}/bench/leader_odometry_bench.cpp)
target_include_directories(leader_odometry_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# leader_sim.hpp
target_include_directories(leader_odometry_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# Only the PCL libraries used here: ${PCL_LIBRARIES} would link all of VTK too.
target_link_libraries(leader_odometry_bench PRIVATE mlm_leader_odometry mlm_sim_core
                      ${PCL_COMMON_LIBRARIES} ${PCL_KDTREE_LIBRARIES} ${PCL_SEARCH_LIBRARIES}
                      ${PCL_REGISTRATION_LIBRARIES} benchmark::benchmark)
# GCC 12 reports Eigen's SSE loads inside PCL's SVD estimation as out of bounds (a known false
# positive of -Warray-bounds); the instantiation is in this TU, so SYSTEM does not hide it.
target_compile_options(leader_odometry_bench PRIVATE -Wno-array-bounds)
target_compile_definitions(leader_odometry_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(leader_odometry_bench)
