# mlm_logs: ROS-free readers of recorded 2D laser logs (CARMEN, xiaofeng419 JSON) and the
# Kuemmerle relation error; mlm_replay_log runs a log through the follower core offline (the graph
# SLAM of mlm_scan_graph by default, FollowerMapper with --mapper).
# Included from tools/CMakeLists.txt: sources are named from the project root.
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(mlm_logs
  ${PROJECT_SOURCE_DIR}/common/src/laser_log.cpp
  ${PROJECT_SOURCE_DIR}/common/src/relations.cpp)
target_include_directories(mlm_logs PUBLIC ${PROJECT_SOURCE_DIR}/common/include)
target_link_libraries(mlm_logs PUBLIC mlm_common PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
mlm_target_options(mlm_logs)

add_executable(mlm_replay_log ${CMAKE_CURRENT_SOURCE_DIR}/replay_log.cpp)
target_link_libraries(mlm_replay_log PRIVATE mlm_logs mlm_scan_graph mlm_follower_core mlm_common
                      nlohmann_json::nlohmann_json)
# Where the default config/replay_log.yaml is read from.
target_compile_definitions(mlm_replay_log PRIVATE MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mlm_target_options(mlm_replay_log)

mlm_add_gtest(laser_log_test mlm_logs ZLIB::ZLIB)  # the test writes gzip files
mlm_add_gtest(relations_test mlm_logs)
# Runs the built tool on a small CARMEN log and reads its outputs back.
mlm_add_gtest(replay_log_test mlm_logs nlohmann_json::nlohmann_json)
target_compile_definitions(replay_log_test PRIVATE
  MLM_REPLAY_LOG_EXE="$<TARGET_FILE:mlm_replay_log>")
add_dependencies(replay_log_test mlm_replay_log)
