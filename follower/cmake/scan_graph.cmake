# mlm_scan_graph: the offline graph-SLAM back end for recorded 2D logs (scan-to-scan chaining,
# loop closures, pose graph) and the occupancy grid of its poses; mlm_replay_log runs logs
# through it. PIC, so that shared libraries may link it. Included from follower/CMakeLists.txt.
add_library(mlm_scan_graph STATIC src/scan_graph.cpp)
set_target_properties(mlm_scan_graph PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(mlm_scan_graph PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_scan_graph PUBLIC mlm_correlative_matcher mlm_pose_graph)
mlm_target_options(mlm_scan_graph)

# Synthetic loops and a wrong loop candidate; the Intel lab log when benchdata is there (mlm_logs,
# from tools/, reads it).
mlm_add_gtest(scan_graph_test mlm_scan_graph mlm_logs yaml-cpp)
