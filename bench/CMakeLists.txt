# Google Benchmark suites; `make bench` runs each and writes output/bench/<suite>.json.
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE mlm_sim_core mlm_follower_core benchmark::benchmark)
target_compile_definitions(sim_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(sim_bench)
