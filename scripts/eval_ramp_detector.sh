#!/usr/bin/env bash
# The ramp detector's figures through OpenCV: AP@0.5 and false detections on the held-out test
# worlds (seeds 200000-200099, 16 views each), and the four_ramps leader route (every ramp
# found? entrance and slope errors after LiDAR fusion). Writes them as one JSON object to $1
# (default: stdout). About 1 min.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
bin="${MLM_BUILD_DIR}/devel/lib/multilevel_mapping"
model="${MODEL:-${MLM_ROOT}/models/ramp_detector.onnx}"
out="${1:-/dev/stdout}"
test_worlds="$("${bin}/mlm_ramp_eval" --model "${model}" --first-seed 200000 --worlds 100 --views 16)"
route="$("${bin}/mlm_ramp_eval" --model "${model}" --world four_ramps)"
printf '{"test_worlds": %s,\n "four_ramps_route": %s}\n' "${test_worlds}" "${route}" > "${out}"
