#!/usr/bin/env bash
# Runs every gtest and rostest through ctest; prints the pass/fail count; non-zero on failure.
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "${MLM_BUILD_DIR}"
log="${MLM_BUILD_DIR}/ctest.log"
# Serially: each rostest starts its own ROS master, and the 2D demo test wants a core to itself.
ctest --output-on-failure --timeout 900 "$@" 2>&1 | tee "${log}"
rc=${PIPESTATUS[0]}
total=$(sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' "${log}" | tail -n 1)
failed=$(sed -n 's/.*, \([0-9]*\) tests failed out of.*/\1/p' "${log}" | tail -n 1)
if [ -n "${total}" ] && [ -n "${failed}" ]; then
  echo "tests: $((total - failed)) passed, ${failed} failed"
else
  echo "tests: ctest printed no summary" >&2
  [ "${rc}" -eq 0 ] && rc=1
fi
exit "${rc}"
