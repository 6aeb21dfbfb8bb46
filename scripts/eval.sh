#!/usr/bin/env bash
# Runs every built-in world (or the given ones: names or world files) with fixed seeds and
# writes output/eval/<world>/report.json and output/eval/summary.md, then scores the ramp
# detector (output/eval/ramp_detector.json).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
SEED="${SEED:-1}"
worlds=("$@")
if [ ${#worlds[@]} -eq 0 ]; then
  for f in "${MLM_ROOT}"/sim/worlds/*.yaml; do worlds+=("$(basename "${f}" .yaml)"); done
fi
eval_dir="${MLM_ROOT}/output/eval"
mkdir -p "${eval_dir}"
reports=()
status=0
for world in "${worlds[@]}"; do
  name="$(basename "${world}" .yaml)"
  echo "eval: ${name}"
  if "${MLM_ROOT}/scripts/demo.sh" "${world}" "${SEED}" "${eval_dir}/${name}"; then
    reports+=("${eval_dir}/${name}/report.json")
    # The leader's pipeline without ROS on the same world, against ground truth: on the
    # world's own leader route, and on the follower's route (up and down the ramps).
    world_file="${world}"
    [ -f "${world_file}" ] || world_file="${MLM_ROOT}/sim/worlds/${world}.yaml"
    routes=()
    if grep -Eq '^[^#]*kind:[[:space:]]*leader' "${world_file}"; then routes+=(leader); fi
    # Not on a route driven by cmd_vel (none to follow), nor on one with a kidnap (the leader
    # would be carried off too, and its odometry's ATE would measure the carry).
    if ! grep -Eq '^[^#]*(route:[[:space:]]*cmd_vel|kidnap:)' "${world_file}"; then
      routes+=(follower)
    fi
    for route in "${routes[@]}"; do
      echo "eval: ${name}: leader pipeline offline on the ${route}'s route"
      "${MLM_BUILD_DIR}/devel/lib/multilevel_mapping/mlm_leader_offline" --world "${world_file}" \
        --route "${route}" --output "${eval_dir}/${name}/leader_offline_${route}" \
        2> "${eval_dir}/${name}/leader_offline_${route}.log" \
        | /usr/bin/python3 "${MLM_ROOT}/scripts/add_leader_offline.py" \
          "${eval_dir}/${name}/report.json" || { echo "eval: ${name}: leader offline failed" >&2; status=1; }
    done
  else
    echo "eval: ${name} failed" >&2
    status=1
  fi
done
# The camera's ramp detector: held-out test worlds and the four_ramps leader route.
echo "eval: ramp detector (output/eval/ramp_detector.json)"
"${MLM_ROOT}/scripts/eval_ramp_detector.sh" "${eval_dir}/ramp_detector.json" ||
  { echo "eval: ramp detector failed" >&2; status=1; }
[ ${#reports[@]} -gt 0 ] && /usr/bin/python3 "${MLM_ROOT}/scripts/eval_summary.py" \
  "${eval_dir}/summary.md" "${reports[@]}"
exit "${status}"
