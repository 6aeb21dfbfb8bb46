#!/usr/bin/env bash
# The unit tests (every gtest; not the rostests and the offline tool runs) built with
# AddressSanitizer and UndefinedBehaviorSanitizer into build_sanitize/, and run: a heap
# overflow, use after free, leak or undefined behaviour fails the test that hit it.
#   scripts/sanitize.sh [ctest args]
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
build="${MLM_SANITIZE_DIR:-${MLM_ROOT}/build_sanitize}"
JOBS="${JOBS:-$(nproc)}"
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
if [ ! -f "${build}/CMakeCache.txt" ]; then
  cmake -S "${MLM_ROOT}" -B "${build}" -DCMAKE_BUILD_TYPE=Release \
    -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON \
    -DCMAKE_CXX_FLAGS="${flags}" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
fi
# The gtests are registered under their target's name; the rostests and the scripted tests are
# left out (their nodes would need the sanitizer's runtime under roslaunch).
exclude='rostest|replay_test|offline_test'
mapfile -t tests < <(cd "${build}" && ctest -N | sed -n 's/.*Test *#[0-9]*: \(.*\)/\1/p' \
                      | grep -Ev "${exclude}")
if [ ${#tests[@]} -eq 0 ]; then
  echo "sanitize: ctest lists no unit test" >&2
  exit 1
fi
cmake --build "${build}" -- -j"${JOBS}" "${tests[@]}"
cd "${build}"
# Leaks are errors too; the ROS and third-party libraries are not instrumented, so their own
# allocations are not checked.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --output-on-failure --timeout 900 -E "${exclude}" "$@"
