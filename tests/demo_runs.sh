# Sourced by the tests that run demo.launch whole: one run per call, each with its own ROS
# master (so nothing else on the machine matters), outputs in ${work}/<run>, the log in
# ${work}/<run>.log. Needs `work` and `here` (the tests folder) set.

free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])'; }

# run_demo <run> <node to kill, or -> <sim times to kill it at, space-separated, or -> [roslaunch args...]
# With a node, tests/kill_at_sim_time.py kills it (SIGKILL) at each time and waits for it to be
# back; its lines go to ${work}/<run>_kills.log.
run_demo() {
  local run="$1" node="$2" times="$3" port launch_pid killer=""
  shift 3
  port=$(free_port)
  export ROS_MASTER_URI="http://localhost:${port}"
  timeout 600 roslaunch -p "${port}" multilevel_mapping demo.launch output_dir:="${work}/${run}" "$@" \
    > "${work}/${run}.log" 2>&1 &
  launch_pid=$!
  if [ "${node}" != "-" ]; then
    # shellcheck disable=SC2086  # the times are separate arguments
    "${here}/kill_at_sim_time.py" "${node}" ${times} > "${work}/${run}_kills.log" 2>&1 &
    killer=$!
  fi
  wait "${launch_pid}" || true
  if [ -n "${killer}" ]; then wait "${killer}" || true; fi
}
