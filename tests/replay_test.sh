#!/usr/bin/env bash
# The pipeline on a rosbag: records the demo's sensor topics on two_level_ramp, replays the bag
# through the follower and the base station without the simulator (replay.launch, in lockstep
# with the pipeline), and checks that the replay gives the live run's maps bit for bit and its
# ATE over every pose, however loaded the machine (rosbag play at a fixed rate does not: on a
# busy machine queues overflow and the replay maps something else).
#   tests/replay_test.sh <build folder>
set -euo pipefail
export MLM_BUILD_DIR="$1"
source "$(dirname "${BASH_SOURCE[0]}")/../scripts/env.sh"
work="${MLM_BUILD_DIR}/replay_test"
rm -rf "${work}"
mkdir -p "${work}"
export ROS_HOME="${work}/ros"

free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])'; }
launch() {  # launch <log> <file> <args...>: its own master, so nothing else on the machine matters
  local log="$1" port; shift
  port=$(free_port)
  ROS_MASTER_URI="http://localhost:${port}" timeout 600 roslaunch -p "${port}" multilevel_mapping "$@" \
    > "${log}" 2>&1 || true
}

launch "${work}/record.log" record.launch bag:="${work}/run.bag" output_dir:="${work}/live"
[ -f "${work}/run.bag" ] || { echo "FAIL: no bag recorded; see ${work}/record.log"; exit 1; }
[ -f "${work}/live/report.json" ] || { echo "FAIL: the live run wrote no report"; exit 1; }
# A bag that misses the first frames replays from wherever the robot then was: say so plainly.
/usr/bin/python3 - "${work}/run.bag" <<'PY'
import sys
import rosbag
with rosbag.Bag(sys.argv[1]) as bag:
    first = next((m.header.stamp.to_sec() for _, m, _ in bag.read_messages(topics=["/follower/scan"])), None)
if first is None or first > 0.25:
    sys.exit(f"FAIL: the bag's first scan is at {first} s, not the run's first frame (0.1 s)")
print(f"bag starts at the first frame: first scan at {first:.2f} s")
PY
launch "${work}/replay.log" replay.launch bag:="${work}/run.bag" output_dir:="${work}/replay"
[ -f "${work}/replay/report.json" ] || { echo "FAIL: the replay wrote no report; see ${work}/replay.log"; exit 1; }

/usr/bin/python3 - "${work}" <<'PY'
import json, sys
work = sys.argv[1]
live = json.load(open(f"{work}/live/report.json"))["robots"]["follower"]
replay = json.load(open(f"{work}/replay/report.json"))["robots"]["follower"]
print("live   ATE", live["ate_rmse_m"], "poses", live["samples"])
if replay["samples"] != live["samples"]:
    print(f"note: the replay's base station got {replay['samples']} of {live['samples']} poses")
print("replay ATE", replay["ate_rmse_m"], "poses", replay["samples"])
ok = replay["samples"] == live["samples"] and all(
    abs(live["ate_rmse_m"][k] - replay["ate_rmse_m"][k]) < 1e-9 for k in ("x", "y", "z", "xyz"))
ok = ok and live["levels_visited"] == replay["levels_visited"]
for level in live["levels_visited"]:
    a = open(f"{work}/live/map_level_{level}.pgm", "rb").read()
    b = open(f"{work}/replay/map_level_{level}.pgm", "rb").read()
    print(f"map level {level}: {'identical' if a == b else 'DIFFERENT'}")
    ok = ok and a == b
print("1 passed, 0 failed" if ok else "0 passed, 1 failed")
sys.exit(0 if ok else 1)
PY
