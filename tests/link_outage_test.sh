#!/usr/bin/env bash
# Store-and-forward over a lossy link: the demo on two_level_ramp three times, the follower's
# grids and poses going to the base station (1) directly, (2) over the world's lossy link
# (2 % loss and more in the far rooms, 20-170 ms, reordering) and (3) over that link with the
# follower out of range from 100 s to 160 s of sim time, twice. The base station's merged maps
# must be the same bit for bit, with every pose; run (3) must show the outage and the resends,
# and its repeat the same relay count and ATE (lockstep: the link's draws and resends repeat).
#   tests/link_outage_test.sh <build folder>
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "${here}/demo_runs.sh" "$1" link_outage_test

world="$(dirname "${BASH_SOURCE[0]}")/../sim/worlds/two_level_ramp.yaml"
/usr/bin/python3 - "${world}" "${work}/outage.yaml" <<'PY'
import sys, yaml
world = yaml.safe_load(open(sys.argv[1]))
world["link"]["outages"] = [{"robot": "follower", "from_s": 100.0, "to_s": 160.0}]
yaml.safe_dump(world, open(sys.argv[2], "w"))
PY

run_demo direct - -
run_demo lossy - - link:=true
run_demo outage - - link:=true world_file:="${work}/outage.yaml" link_queue_dir:="${work}/queues"
run_demo repeat - - link:=true world_file:="${work}/outage.yaml"

/usr/bin/python3 - "${work}" <<'PY'
import json, os, re, sys
work = sys.argv[1]
ok = True
def check(condition, what):
    global ok
    print(("ok:   " if condition else "FAIL: ") + what)
    ok = ok and condition
runs = {}
for run in ("direct", "lossy", "outage", "repeat"):
    path = f"{work}/{run}/report.json"
    check(os.path.exists(path), f"{run} run wrote its report (log: {work}/{run}.log)")
    if not os.path.exists(path):
        sys.exit(1)
    runs[run] = json.load(open(path))
direct = runs["direct"]["robots"]["follower"]
for run in ("lossy", "outage"):
    robot = runs[run]["robots"]["follower"]
    check(robot["samples"] == direct["samples"], f"{run}: {robot['samples']} of {direct['samples']} poses")
    check(robot["levels_visited"] == direct["levels_visited"], f"{run}: levels {robot['levels_visited']}")
    for level in direct["levels_visited"]:
        a = open(f"{work}/direct/map_level_{level}.pgm", "rb").read()
        b = open(f"{work}/{run}/map_level_{level}.pgm", "rb").read()
        check(a == b, f"{run}: merged map level {level} equals the direct run's cell for cell")
    link = runs[run]["link"]["follower"]
    check(link["queued_at_end"] == 0, f"{run}: the follower's queue is empty at the end")
    print(f"      {run}: link {json.dumps(link)}")
log = open(f"{work}/outage.log").read()
check(re.search(r"link of follower lost at 100\.0 s", log) is not None, "outage: the link went at 100 s")
check(re.search(r"link of follower back at 160\.0 s", log) is not None, "outage: and came back at 160 s")
check(runs["outage"]["link"]["follower"]["packets_resent"] > runs["lossy"]["link"]["follower"]["packets_resent"],
      "outage: more resends than without it")
check(len(os.listdir(f"{work}/queues/follower")) <= 1, "outage: the on-disk queue is empty but for its seq file")
# Up to the run's end the link repeats exactly: the relay's count at the end, every packet and
# acknowledgement and its fate. (The robot's totals may differ by a resend: after the run the
# last acknowledgements go by wall time.)
def relay_count(run):
    found = re.findall(r"\[sim\] link of follower: [^\x1b\n]*", open(f"{work}/{run}.log").read())
    return found[-1] if found else None
check(relay_count("outage") is not None and relay_count("outage") == relay_count("repeat"),
      f"repeat: the relay's count is the same: {relay_count('repeat')}")
check(runs["repeat"]["robots"]["follower"]["ate_rmse_m"] == runs["outage"]["robots"]["follower"]["ate_rmse_m"],
      "repeat: the same ATE")
print("1 passed, 0 failed" if ok else "0 passed, 1 failed")
sys.exit(0 if ok else 1)
PY
