# mlm_map_alignment: unknown-start alignment of two robots' grids (Carpin's Hough-spectrum map
# merging). PIC, so that shared base-station libraries can link it.
add_library(mlm_map_alignment STATIC src/map_alignment.cpp src/map_alignment_grids.cpp
            src/map_alignment_spectra.cpp src/map_alignment_correlation.cpp
            src/map_alignment_icp.cpp)
set_target_properties(mlm_map_alignment PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(mlm_map_alignment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mlm_map_alignment PUBLIC mlm_common)
mlm_target_options(mlm_map_alignment)

mlm_add_gtest(map_alignment_test mlm_map_alignment)

# GridMerge/ours (simulated buildings) and GridMerge/ours/intel (the Intel-lab crops of
# shared/benchdata). OpenCV only reads the PNGs here; it stays out of the library.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
add_executable(map_merge_bench ${PROJECT_SOURCE_DIR}/bench/map_merge_bench.cpp)
target_include_directories(map_merge_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(map_merge_bench PRIVATE mlm_map_alignment ${OpenCV_LIBS} benchmark::benchmark)
target_compile_definitions(map_merge_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(map_merge_bench)
