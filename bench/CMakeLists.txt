# Google Benchmark suites; `make bench` runs each and writes output/bench/<suite>.json.
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE mlm_sim_core mlm_follower_core benchmark::benchmark)
target_compile_definitions(sim_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(sim_bench)

# The follower's ICP against PCL's ICP and GICP. PCL's registration headers make this one slow
# translation unit; nothing else includes them.
find_package(PCL 1.10 REQUIRED COMPONENTS common registration)
add_executable(follower_icp_bench follower_icp_bench.cpp)
target_include_directories(follower_icp_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
# Only the PCL libraries used here: ${PCL_LIBRARIES} would link all of VTK too.
target_link_libraries(follower_icp_bench PRIVATE mlm_follower_core mlm_scan_graph mlm_sim_core mlm_logs
                      ${PCL_COMMON_LIBRARIES} ${PCL_REGISTRATION_LIBRARIES} benchmark::benchmark)
# GCC 12 reports Eigen's SSE loads inside PCL's SVD estimation as out of bounds (a known false
# positive of -Warray-bounds); the instantiation is in this TU, so SYSTEM does not hide it.
target_compile_options(follower_icp_bench PRIVATE -Wno-array-bounds)
target_compile_definitions(follower_icp_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(follower_icp_bench)

# Grid increments over the robots' link against whole grids and raw scans (the Intel log).
add_executable(link_bench link_bench.cpp)
target_link_libraries(link_bench PRIVATE mlm_link mlm_logs benchmark::benchmark)
target_compile_definitions(link_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(link_bench)
