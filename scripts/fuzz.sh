#!/usr/bin/env bash
# Fuzzes each parser of files people hand us for FUZZ_SECONDS (default 60) with libFuzzer, under
# ASan and UBSan (build_sanitize/, shared with make sanitize). Each target starts from its seeds
# and the crashers found so far, and keeps what it learns in build_sanitize/fuzz_corpus/<target>.
# A crash, a leak, undefined behaviour, an exception other than InputError, a 10 s input or
# 2 GiB of memory fails the run and leaves the input in build_sanitize/fuzz_crashes/<target>/;
# once fixed it goes into fuzz/regressions/<target>/, which every ctest run replays.
#   scripts/fuzz.sh [target...]     targets: world map_server laser_log link config (default: all)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/sanitize_build.sh"
seconds="${FUZZ_SECONDS:-60}"
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(world map_server laser_log link config)
declare -A seeds=(
  [world]="${MLM_ROOT}/sim/worlds"
  [map_server]="${MLM_ROOT}/fuzz/seeds/map_server"
  [laser_log]="${MLM_ROOT}/fuzz/seeds/laser_log"
  [link]="${MLM_ROOT}/fuzz/seeds/link"
  [config]="${MLM_ROOT}/config"
)
for target in "${targets[@]}"; do
  [ -n "${seeds[${target}]:-}" ] || { echo "fuzz: no target '${target}' (${!seeds[*]})" >&2; exit 2; }
done
sanitize_build "${targets[@]/#/fuzz_}"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
failed=()
for target in "${targets[@]}"; do
  corpus="${MLM_SANITIZE_DIR}/fuzz_corpus/${target}"
  crashes="${MLM_SANITIZE_DIR}/fuzz_crashes/${target}"
  mkdir -p "${corpus}" "${crashes}"
  log="${MLM_SANITIZE_DIR}/fuzz_${target}.log"
  echo "fuzz: ${target} for ${seconds} s (log ${log})"
  if "${MLM_SANITIZE_DIR}/devel/lib/multilevel_mapping/fuzz_${target}" \
       -max_total_time="${seconds}" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
       -artifact_prefix="${crashes}/" "${corpus}" "${seeds[${target}]}" \
       "${MLM_ROOT}/fuzz/regressions/${target}" > "${log}" 2>&1; then
    grep -E "DONE" "${log}" | tail -1 | sed "s/^/  /"
  else
    failed+=("${target}")
    tail -40 "${log}" >&2
    echo "fuzz: ${target} FAILED; the input is in ${crashes}/" >&2
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: ${#failed[@]} of ${#targets[@]} targets failed: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, no failure"
