# mlm_leader_floor: the leader's preprocessing (range, ROI, voxel grid) and floor/ramp removal.
# PCL is needed only by src/floor_removal.cpp, and only the PCL libraries it uses are linked
# (${PCL_LIBRARIES} would pull in all of VTK); `filters` is for the benchmark's VoxelGrid.
# PIC, so that shared leader libraries can link it.
find_package(PCL 1.10 REQUIRED COMPONENTS common filters sample_consensus segmentation)

add_library(mlm_leader_floor STATIC src/preprocess.cpp src/floor_removal.cpp)
set_target_properties(mlm_leader_floor PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(mlm_leader_floor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(mlm_leader_floor SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(mlm_leader_floor PUBLIC mlm_common Eigen3::Eigen
                      PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES}
                              ${PCL_SEGMENTATION_LIBRARIES})
mlm_target_options(mlm_leader_floor)

mlm_add_gtest(preprocess_test mlm_leader_floor)
# The acceptance run simulates every built-in world with a route (about 50 s in Release).
mlm_add_gtest(floor_removal_test mlm_leader_floor mlm_sim_core)

# Preprocess/{ours,pcl_voxel_grid} and FloorRemoval/{ours,ours_full_turn,pcl_sac} on a
# simulated turn and on the KITTI scans of shared/benchdata; `make bench` runs the suites that
# scripts/bench.sh lists.
add_executable(floor_removal_bench ${PROJECT_SOURCE_DIR}/bench/floor_removal_bench.cpp)
target_include_directories(floor_removal_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(floor_removal_bench PRIVATE mlm_leader_floor mlm_sim_core
                      ${PCL_COMMON_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
                      ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES}
                      benchmark::benchmark)
target_compile_definitions(floor_removal_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(floor_removal_bench)
