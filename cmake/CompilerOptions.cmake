# Warnings as errors on our own targets only; third-party headers come in as SYSTEM includes so
# their warnings never stop the build. No tuning for the build machine: binaries and Eigen
# alignment must not depend on the machine that built them.
function(mlm_target_options target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Werror)
endfunction()

# A gtest unit test: tests/<name>.cpp linked with the given libraries, registered with ctest.
function(mlm_add_gtest name)
  add_executable(${name} ${PROJECT_SOURCE_DIR}/tests/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  mlm_target_options(${name})
  target_compile_definitions(${name} PRIVATE
    MLM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name} --gtest_output=xml:${CMAKE_BINARY_DIR}/test_results/${name}.xml)
endfunction()
