# mlm_pose_graph: the follower's 2D pose graph for loop closures. Ceres is linked privately and
# included only by src/pose_graph.cpp, so it stays out of every other translation unit.
find_package(Ceres REQUIRED)
add_library(mlm_pose_graph STATIC src/pose_graph.cpp)
target_include_directories(mlm_pose_graph PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_pose_graph PUBLIC mlm_common PRIVATE Ceres::ceres)
set_target_properties(mlm_pose_graph PROPERTIES POSITION_INDEPENDENT_CODE ON)  # shared libraries link it
mlm_target_options(mlm_pose_graph)

mlm_add_gtest(pose_graph_test mlm_pose_graph)
