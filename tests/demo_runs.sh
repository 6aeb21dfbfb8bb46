# Sourced by the tests that run demo.launch whole, as
#   here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
#   source "${here}/demo_runs.sh" <build folder> <test name>
# which sets up the environment and an empty work folder ${work} (<build folder>/<test name>).
# run_demo then runs the demo once per call, each with its own ROS master (so nothing else on
# the machine matters), outputs in ${work}/<run>, the log in ${work}/<run>.log.
export MLM_BUILD_DIR="$1"
source "${here}/../scripts/env.sh"
work="$(realpath -m "${MLM_BUILD_DIR}")/$2"  # absolute: nodes run in ROS_HOME
rm -rf "${work}"
mkdir -p "${work}"
export ROS_HOME="${work}/ros"

free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])'; }

# run_demo <run> <node to kill, or -> <sim times to kill it at, space-separated, or -> [roslaunch args...]
# With a node, tests/kill_at_sim_time.py kills it (SIGKILL) at each time and waits for it to be
# back; its lines go to ${work}/<run>_kills.log. With DEMO_CALL="<service> <sim time>" set,
# tests/call_at_sim_time.py calls that std_srvs/Trigger service then (${work}/<run>_call.log).
run_demo() {
  local run="$1" node="$2" times="$3" port launch_pid killer="" caller=""
  shift 3
  port=$(free_port)
  export ROS_MASTER_URI="http://localhost:${port}"
  timeout 600 roslaunch -p "${port}" multilevel_mapping demo.launch output_dir:="${work}/${run}" "$@" \
    > "${work}/${run}.log" 2>&1 &
  launch_pid=$!
  if [ -n "${DEMO_CALL:-}" ]; then
    # Its private parameters go to the master as it starts: the master must be up.
    for _ in $(seq 300); do
      /usr/bin/python3 -c 'import rosgraph, sys; sys.exit(0 if rosgraph.is_master_online() else 1)' && break
      sleep 0.1
    done
    # shellcheck disable=SC2086  # service and time are separate words
    set -- ${DEMO_CALL}
    "${here}/call_at_sim_time.py" _service:="$1" _at_s:="$2" > "${work}/${run}_call.log" 2>&1 &
    caller=$!
  fi
  if [ "${node}" != "-" ]; then
    # shellcheck disable=SC2086  # the times are separate arguments
    "${here}/kill_at_sim_time.py" "${node}" ${times} > "${work}/${run}_kills.log" 2>&1 &
    killer=$!
  fi
  wait "${launch_pid}" || true
  if [ -n "${killer}" ]; then wait "${killer}" || true; fi
  if [ -n "${caller}" ]; then wait "${caller}" || true; fi
}
