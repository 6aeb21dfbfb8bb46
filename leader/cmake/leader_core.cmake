# mlm_leader_features: the leader's edge features F_L:A, their pseudo-scan, OM_A (one grid per
# level) and the cloud synchronizer. The grids use the follower's inverse sensor model, so the
# base station merges both robots' grids alike.
add_library(mlm_leader_features
  src/cloud_sync.cpp
  src/edge_features.cpp
  src/features_state.cpp
  src/level_grids.cpp)
target_include_directories(mlm_leader_features PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_leader_features PUBLIC mlm_common mlm_follower_core)
mlm_target_options(mlm_leader_features)

mlm_add_gtest(edge_features_test mlm_leader_features mlm_sim_core)
mlm_add_gtest(cloud_sync_test mlm_leader_features)
mlm_add_gtest(leader_features_state_test mlm_leader_features)

# mlm_leader_core: the whole per-turn pipeline (LeaderMapper) over the stage libraries, and the
# node's config; PCL, OctoMap and Ceres stay inside those.
add_library(mlm_leader_core
  src/leader_mapper.cpp
  src/leader_state.cpp
  src/leader_export.cpp
  src/node_config.cpp)
target_include_directories(mlm_leader_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_leader_core PUBLIC mlm_leader_features mlm_leader_floor mlm_leader_map
                      mlm_leader_odometry mlm_link)
mlm_target_options(mlm_leader_core)

# mlm_leader_ros: sensor_msgs <-> the core; leader_node: the thin shell.
add_library(mlm_leader_ros ros/src/cloud_conversions.cpp)
target_include_directories(mlm_leader_ros PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/ros/include)
target_link_libraries(mlm_leader_ros PUBLIC mlm_leader_features mlm_leader_map mlm_ros_common)
add_dependencies(mlm_leader_ros ${PROJECT_NAME}_generate_messages_cpp)
mlm_target_options(mlm_leader_ros)

add_executable(leader_node src/leader_node.cpp)
target_link_libraries(leader_node PRIVATE mlm_leader_core mlm_leader_ramps mlm_leader_ros
                      mlm_follower_ros mlm_link_ros)
mlm_target_options(leader_node)

mlm_add_gtest(leader_mapper_test mlm_leader_core mlm_sim_core)
mlm_add_gtest(cloud_conversions_test mlm_leader_ros)

# LeaderScan/ours and LeaderPipeline/ours: the per-turn pipeline on simulated turns.
add_executable(leader_scan_bench ${PROJECT_SOURCE_DIR}/bench/leader_scan_bench.cpp)
target_include_directories(leader_scan_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # leader_sim.hpp
target_link_libraries(leader_scan_bench PRIVATE mlm_leader_core mlm_sim_core benchmark::benchmark)
target_compile_definitions(leader_scan_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(leader_scan_bench)
