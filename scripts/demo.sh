#!/usr/bin/env bash
# Runs the demo on a world (default two_level_ramp) end to end and prints the results table.
#   scripts/demo.sh [world name or world file] [seed] [output dir]
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
world="${1:-two_level_ramp}"
seed="${2:-1}"
if [ -f "${world}" ]; then
  world_file="$(cd "$(dirname "${world}")" && pwd)/$(basename "${world}")"
  name="$(basename "${world}" .yaml)"
else
  world_file="${MLM_ROOT}/sim/worlds/${world}.yaml"
  name="${world}"
  [ -f "${world_file}" ] || { echo "demo: no built-in world '${world}' (see sim/worlds/)" >&2; exit 2; }
fi
output_dir="${3:-${MLM_ROOT}/output/${name}}"
# A world whose robot has no route (route: cmd_vel) is driven by the follower's navigator.
drive=false
if grep -Eq '^[^#]*route:[[:space:]]*cmd_vel' "${world_file}"; then drive=true; fi
# A world with a leader robot runs the leader's pipeline too.
leader=false
if grep -Eq '^[^#]*kind:[[:space:]]*leader' "${world_file}"; then leader=true; fi
rm -rf "${output_dir}"
mkdir -p "${output_dir}"
# A team (robots other than one follower named follower and one leader named leader, e.g.
# four_robots, eight_robots): scripts/team_launch.py writes its launch file from the world's
# robots list.
launch_file=(multilevel_mapping demo.launch)
launch_args=(drive:="${drive}" leader:="${leader}")
team=$(/usr/bin/python3 -c '
import sys, yaml
robots = yaml.safe_load(open(sys.argv[1])).get("robots") or []
names = sorted((r.get("name"), r.get("kind")) for r in robots)
print("false" if names in ([("follower", "follower")], [("follower", "follower"), ("leader", "leader")]) else "true")
' "${world_file}")
if [ "${team}" = true ]; then
  /usr/bin/python3 "${MLM_ROOT}/scripts/team_launch.py" "${world_file}" "${output_dir}/team.launch"
  launch_file=("${output_dir}/team.launch")
  launch_args=()
fi
# Each run gets its own ROS master on a free port, so a demo never talks to another one.
port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI="http://localhost:${port}"
export ROS_HOME="${output_dir}/ros"
if [ "${team}" = true ]; then
  echo "demo: world ${name} (a team: ${output_dir}/team.launch), seed ${seed}, outputs in ${output_dir}"
else
  echo "demo: world ${name}, seed ${seed}, follower drives itself: ${drive}, leader: ${leader}, outputs in ${output_dir}"
fi
roslaunch -p "${port}" "${launch_file[@]}" world_file:="${world_file}" seed:="${seed}" \
  output_dir:="${output_dir}" ${launch_args[@]+"${launch_args[@]}"} > "${output_dir}/roslaunch.log" 2>&1 &
launch_pid=$!
# Progress lines from the simulator while it runs.
tail -n +1 -f "${output_dir}/roslaunch.log" --pid "${launch_pid}" | grep --line-buffered -E "\[sim\] |base_station: |WARN|ERROR|FATAL" || true
wait "${launch_pid}" || true
if [ ! -f "${output_dir}/report.json" ]; then
  echo "demo: the run wrote no report; see ${output_dir}/roslaunch.log" >&2
  exit 1
fi
# Map figures against the world's surfaces (the simulator's ground truth) go into the report.
"${MLM_BUILD_DIR}/devel/lib/multilevel_mapping/mlm_evaluate_maps" "${world_file}" "${output_dir}" \
  | /usr/bin/python3 "${MLM_ROOT}/scripts/add_map_metrics.py" "${output_dir}/report.json"
/usr/bin/python3 "${MLM_ROOT}/scripts/print_report.py" "${output_dir}/report.json"
