#!/usr/bin/env bash
# The unit tests (every gtest, and the fuzz targets over their seeds and regressions; not the
# rostests and the offline tool runs) built with clang's AddressSanitizer and
# UndefinedBehaviorSanitizer into build_sanitize/ (shared with make fuzz), and run: a heap
# overflow, use after free, leak or undefined behaviour fails the test that hit it.
#   scripts/sanitize.sh [ctest args]
# The whole-route acceptance tests are left out (MLM_SANITIZE_GTEST_FILTER): they run the code
# of the short tests on ten times the data and would take a quarter of an hour under ASan;
# make test runs them.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/sanitize_build.sh"
# The gtests are registered under their target's name; the rostests and the scripted tests are
# left out (their nodes would need the sanitizer's runtime under roslaunch).
exclude='rostest|replay_test|link_outage_test|crash_test|offline_test|multi_machine_test|team_test|team_eight_test'
mapfile -t tests < <(cd "${MLM_SANITIZE_DIR}" && ctest -N | sed -n 's/.*Test *#[0-9]*: \(.*\)/\1/p' \
                      | grep -Ev "${exclude}" | sed 's/^fuzz_\(.*\)_regressions$/fuzz_\1/')
if [ ${#tests[@]} -eq 0 ]; then
  echo "sanitize: ctest lists no unit test" >&2
  exit 1
fi
sanitize_build "${tests[@]}"
cd "${MLM_SANITIZE_DIR}"
# Leaks are errors too; the ROS and third-party libraries are not instrumented, so their own
# allocations are not checked.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export GTEST_FILTER="${MLM_SANITIZE_GTEST_FILTER:--FloorRemovalAcceptance.*:Worlds/LeaderRunAte.*}"
ctest --output-on-failure --timeout 900 -E "${exclude}" "$@"
