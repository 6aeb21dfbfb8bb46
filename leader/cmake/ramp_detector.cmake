# mlm_leader_ramps: the camera's ramp detector through OpenCV's dnn module (OpenCV stays in
# src/ramp_detector.cpp) and its fusion with the 3D LiDAR (Eigen only).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc dnn)
add_library(mlm_leader_ramps src/ramp_detector.cpp src/ramp_fusion.cpp src/ramp_fusion_state.cpp)
target_include_directories(mlm_leader_ramps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(mlm_leader_ramps SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(mlm_leader_ramps PUBLIC mlm_common PRIVATE opencv_core opencv_imgproc
                      opencv_dnn)
mlm_target_options(mlm_leader_ramps)

mlm_add_gtest(ramp_detector_test mlm_leader_ramps mlm_sim_core opencv_core opencv_imgproc
              opencv_imgcodecs)
target_include_directories(ramp_detector_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
mlm_add_gtest(ramp_fusion_test mlm_leader_ramps mlm_sim_core)
mlm_add_gtest(ramp_fusion_state_test mlm_leader_ramps)

# RampDetector/ours: one 320 x 240 frame, one thread.
add_executable(ramp_detector_bench ${PROJECT_SOURCE_DIR}/bench/ramp_detector_bench.cpp)
target_link_libraries(ramp_detector_bench PRIVATE mlm_leader_ramps mlm_sim_core opencv_core
                      benchmark::benchmark)
target_compile_definitions(ramp_detector_bench PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(ramp_detector_bench SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
mlm_target_options(ramp_detector_bench)
