# mlm_scan_filter: the follower's Delaunay/Voronoi scan filter. CGAL is needed only by its .cpp;
# its headers live under /usr/include, so -Werror never sees their warnings. PIC, so that the
# shared follower libraries can link it.
find_package(CGAL REQUIRED)

add_library(mlm_scan_filter STATIC src/scan_filter.cpp)
set_target_properties(mlm_scan_filter PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(mlm_scan_filter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_scan_filter PUBLIC mlm_common PRIVATE CGAL::CGAL)
mlm_target_options(mlm_scan_filter)

mlm_add_gtest(scan_filter_test mlm_scan_filter mlm_sim_core)

# ScanFilter/ours: one 720-beam scan; `make bench` runs the suites that scripts/bench.sh lists.
add_executable(scan_filter_bench ${PROJECT_SOURCE_DIR}/bench/scan_filter_bench.cpp)
target_link_libraries(scan_filter_bench PRIVATE mlm_scan_filter mlm_sim_core benchmark::benchmark)
target_compile_definitions(scan_filter_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(scan_filter_bench)
