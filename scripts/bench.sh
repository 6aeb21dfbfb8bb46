#!/usr/bin/env bash
# Runs every benchmark suite; JSON in output/bench/<suite>.json, the console table on stdout.
# Quote medians: the suites repeat each benchmark and report median and spread.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
out="${MLM_ROOT}/output/bench"
mkdir -p "${out}"
for suite in sim_bench follower_icp_bench scan_filter_bench correlative_matcher_bench navigation_bench \
    map_merge_bench mcl_bench floor_removal_bench map_insert_bench leader_odometry_bench \
    leader_scan_bench ramp_detector_bench link_bench; do
  echo "bench: ${suite}"
  "${MLM_BUILD_DIR}/devel/lib/multilevel_mapping/${suite}" --benchmark_repetitions=5 \
    --benchmark_report_aggregates_only=true --benchmark_out="${out}/${suite}.json" \
    --benchmark_out_format=json "$@"
done
