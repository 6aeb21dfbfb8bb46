# Fuzz targets for the parsers of files people hand us: world YAML, map_server maps, laser logs,
# node parameter files; and of what arrives over the robots' link (packets, grid increments). Built in every build: with -DMLM_FUZZ=ON (clang; scripts/fuzz.sh, make
# fuzz) they link libFuzzer; otherwise fuzz/replay_main.cpp, and ctest feeds each its seeds and
# the crashers found so far (fuzz/regressions/<target>/), so a fixed crash stays fixed.
option(MLM_FUZZ "Link the fuzz targets with libFuzzer (needs clang and -fsanitize=fuzzer-no-link)" OFF)

set(MLM_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
function(mlm_add_fuzz_target name seeds)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  mlm_target_options(fuzz_${name})
  set(runs_once)
  if(MLM_FUZZ)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set(runs_once -runs=0)  # libFuzzer: run the corpus once, no fuzzing
  else()
    target_sources(fuzz_${name} PRIVATE replay_main.cpp)
  endif()
  add_test(NAME fuzz_${name}_regressions
           COMMAND fuzz_${name} ${runs_once} ${seeds} ${MLM_FUZZ_DIR}/regressions/${name})
endfunction()

mlm_add_fuzz_target(world ${PROJECT_SOURCE_DIR}/sim/worlds mlm_sim_core)
mlm_add_fuzz_target(map_server ${MLM_FUZZ_DIR}/seeds/map_server mlm_common)
mlm_add_fuzz_target(laser_log ${MLM_FUZZ_DIR}/seeds/laser_log mlm_logs)
mlm_add_fuzz_target(link ${MLM_FUZZ_DIR}/seeds/link mlm_link)
mlm_add_fuzz_target(config ${PROJECT_SOURCE_DIR}/config
                    mlm_sim_core mlm_follower_core mlm_leader_core mlm_base_station_core)
