# mlm_leader_map: the leader's sparse voxel map and multi-level 2.5D surface map, with their
# exports. OctoMap only in map_export.cpp (the .bt writer), OpenCV only in elevation_image.cpp;
# both are installed under /usr/include, and come in as SYSTEM so -Werror never sees them.
# PIC, so that shared leader libraries can link it.
find_package(octomap REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(mlm_leader_map STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/src/voxel_map.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/map_state.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/surface_map.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/surface_levels.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/surface_ramps.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/map_export.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/elevation_image.cpp)
set_target_properties(mlm_leader_map PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(mlm_leader_map PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(mlm_leader_map SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS}
                           ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mlm_leader_map PUBLIC mlm_common Eigen3::Eigen
                      PRIVATE ${OCTOMAP_LIBRARIES} ${OpenCV_LIBS})
mlm_target_options(mlm_leader_map)

# mlm_leader_map_eval: scoring against the simulator's geometry, kept out of the map itself.
add_library(mlm_leader_map_eval STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/surface_map_eval.cpp)
set_target_properties(mlm_leader_map_eval PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(mlm_leader_map_eval PUBLIC mlm_leader_map mlm_sim_core)
mlm_target_options(mlm_leader_map_eval)

# The tests read the .bt back with OctoMap and the PNGs with OpenCV.
mlm_add_gtest(voxel_map_test mlm_leader_map ${OCTOMAP_LIBRARIES})
target_include_directories(voxel_map_test SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
mlm_add_gtest(surface_map_test mlm_leader_map mlm_leader_map_eval mlm_sim_core ${OpenCV_LIBS})
target_include_directories(surface_map_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
mlm_add_gtest(voxel_map_state_test mlm_leader_map)

# MapInsert/ours vs MapInsert/octomap (OcTree::insertPointCloud), on simulated leader scans and
# the KITTI scans of shared/benchdata; `make bench` runs the suites that scripts/bench.sh lists.
add_executable(map_insert_bench ${PROJECT_SOURCE_DIR}/bench/map_insert_bench.cpp)
target_include_directories(map_insert_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # leader_sim.hpp
target_include_directories(map_insert_bench SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(map_insert_bench PRIVATE mlm_leader_map mlm_sim_core ${OCTOMAP_LIBRARIES}
                      benchmark::benchmark)
target_compile_definitions(map_insert_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(map_insert_bench)
