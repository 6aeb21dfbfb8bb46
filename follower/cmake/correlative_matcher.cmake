# mlm_correlative_matcher: the follower's correlative scan matcher (likelihood grid, max-pooled
# pyramid, branch and bound) for poses too far off for ICP: raw odometry and loop closures.
# Included from follower/CMakeLists.txt.
add_library(mlm_correlative_matcher STATIC src/correlative_matcher.cpp)
target_include_directories(mlm_correlative_matcher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_correlative_matcher PUBLIC mlm_follower_core)
set_target_properties(mlm_correlative_matcher PROPERTIES POSITION_INDEPENDENT_CODE ON)  # shared libraries link it
mlm_target_options(mlm_correlative_matcher)

# Synthetic rooms, and the Intel lab log chained scan to scan by mlm_scan_graph when benchdata is
# there (mlm_logs, from tools/, reads it).
mlm_add_gtest(correlative_matcher_test mlm_scan_graph mlm_logs yaml-cpp)

# CorrelativeMatch/ours: 180-beam Intel scans against the 10 before them, scan-to-scan and
# loop-closure windows; CorrelativeTarget/ours: building their grids.
add_executable(correlative_matcher_bench ${PROJECT_SOURCE_DIR}/bench/correlative_matcher_bench.cpp)
target_link_libraries(correlative_matcher_bench PRIVATE mlm_correlative_matcher mlm_logs benchmark::benchmark)
target_compile_definitions(correlative_matcher_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(correlative_matcher_bench)
