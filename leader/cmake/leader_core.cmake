# mlm_leader_core: the leader's edge features F_L:A, its pseudo-scan and OM_A (one grid per
# level). The grids use the follower's inverse sensor model, so the base station merges both
# robots' grids alike.
add_library(mlm_leader_core
  src/cloud_sync.cpp
  src/edge_features.cpp
  src/level_grids.cpp)
target_include_directories(mlm_leader_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_leader_core PUBLIC mlm_common mlm_follower_core)
mlm_target_options(mlm_leader_core)

mlm_add_gtest(edge_features_test mlm_leader_core mlm_sim_core)
mlm_add_gtest(cloud_sync_test mlm_leader_core)
