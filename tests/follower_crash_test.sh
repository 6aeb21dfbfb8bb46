#!/usr/bin/env bash
# The follower killed (SIGKILL: no shutdown) twice in a run, at 105 s and 203 s of sim time, on
# two_level_ramp with its grids and poses going to the base station over the lossy link. The
# launch restarts it; it resumes its map from its checkpoint, replays the inputs journaled
# since, its link queue (on disk) sends what the base station has not acknowledged, and the
# simulator sends the frame it missed again. Against the same run without crashes: the merged
# maps the same cell for cell, every one of the follower's poses the same to the bit, the queue
# empty at the end, no lockstep timeout waited out, the finished run's checkpoint gone. The
# same on explore_rooms, where the follower drives itself (drive:=true): killed at 80 s and
# 170 s it must resume its navigation too, and drive and map as without crashes. Then a
# run that finds a follower checkpoint it cannot use, and a link queue beside it: it must say
# so, move both aside and start empty.
#   tests/follower_crash_test.sh <build folder>
set -euo pipefail
export MLM_BUILD_DIR="$1"
source "$(dirname "${BASH_SOURCE[0]}")/../scripts/env.sh"
work="$(realpath -m "${MLM_BUILD_DIR}")/follower_crash_test"  # absolute: nodes run in ROS_HOME
rm -rf "${work}"
mkdir -p "${work}"
export ROS_HOME="${work}/ros"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "${here}/demo_runs.sh"

run_demo reference - - link:=true
run_demo crashed /follower/follower_node "105 203" link:=true
run_demo explore_reference - - link:=true world:=explore_rooms drive:=true
run_demo explore_crashed /follower/follower_node "80 170" link:=true world:=explore_rooms drive:=true
mkdir -p "${work}/unusable/checkpoint_follower/link_queue"
echo "not a checkpoint" > "${work}/unusable/checkpoint_follower/follower.ckpt"
echo "7" > "${work}/unusable/checkpoint_follower/link_queue/next_seq"
run_demo unusable - - link:=true

/usr/bin/python3 - "${work}" <<'PY'
import json, os, re, sys
work = sys.argv[1]
ok = True
def check(condition, what):
    global ok
    print(("ok:   " if condition else "FAIL: ") + what)
    ok = ok and condition
runs = {}
for run in ("reference", "crashed"):
    path = f"{work}/{run}/report.json"
    check(os.path.exists(path), f"{run} run wrote its report (log: {work}/{run}.log)")
    if not os.path.exists(path):
        sys.exit(1)
    runs[run] = json.load(open(path))
kills = open(f"{work}/crashed_kills.log").read()
print("      " + kills.strip().replace("\n", "\n      "))
check(kills.count("killed /follower/follower_node") == 2 and kills.count("is back") == 2,
      "the follower was killed twice and came back twice")
log = open(f"{work}/crashed.log").read()
resumes = re.findall(r"\[follower\] resumed from \S+follower\.ckpt \(sim time [0-9.]+ s\) and [0-9]+ messages journaled since", log)
print("      " + "\n      ".join(resumes))
check(len(resumes) == 2, "it resumed its map from its checkpoint both times")
reference = runs["reference"]["robots"]["follower"]
crashed = runs["crashed"]["robots"]["follower"]
check(crashed["levels_visited"] == reference["levels_visited"], f"levels {crashed['levels_visited']}")
for level in reference["levels_visited"]:
    a = open(f"{work}/reference/map_level_{level}.pgm", "rb").read()
    b = open(f"{work}/crashed/map_level_{level}.pgm", "rb").read()
    check(a == b, f"merged map level {level} equals the run without crashes cell for cell")
def lines(run, name):
    return open(f"{work}/{run}/trajectories/follower_{name}.tum").read().splitlines()
check(lines("crashed", "estimate") == lines("reference", "estimate"),
      f"all {len(lines('reference', 'estimate')) - 1} of the follower's poses, the same to the bit")
def ate_xy(robot):
    ate = robot["ate_rmse_m"]
    return (ate["x"] ** 2 + ate["y"] ** 2) ** 0.5
check(abs(ate_xy(crashed) - ate_xy(reference)) < 1e-9,
      f"follower's ATE xy {ate_xy(crashed):.4f} m, without crashes {ate_xy(reference):.4f} m")
resends = re.findall(r"\[sim\] /follower/frame_done acknowledges again after it was gone: the frame at [0-9.]+ s goes to follower again", log)
# A follower killed after it acknowledged a frame misses the next one, which the simulator
# sends it again; one killed before that has it in its journal. Never more than once a crash.
check(len(resends) <= 2, f"the simulator sent a frame the follower missed again in {len(resends)} of the 2 crashes")
check("sent no acknowledgement" not in log, "  and waited out no lockstep timeout")
link = runs["crashed"]["link"]["follower"]
check(link["queued_at_end"] == 0, "the follower's queue is empty at the end")
check(not os.path.exists(f"{work}/crashed/checkpoint_follower"), "the finished run's checkpoint is removed")
for run in ("explore_reference", "explore_crashed"):
    check(os.path.exists(f"{work}/{run}/report.json"), f"{run} run wrote its report (log: {work}/{run}.log)")
explore_log = open(f"{work}/explore_crashed.log").read()
explore_kills = open(f"{work}/explore_crashed_kills.log").read()
check(explore_kills.count("is back") == 2 and
      len(re.findall(r"\[follower\] resumed from \S+follower\.ckpt", explore_log)) == 2,
      "explore_rooms, driving itself: killed twice, resumed twice")
explore_reference = json.load(open(f"{work}/explore_reference/report.json"))["robots"]["follower"]
for level in explore_reference["levels_visited"]:
    a = open(f"{work}/explore_reference/map_level_{level}.pgm", "rb").read()
    b = open(f"{work}/explore_crashed/map_level_{level}.pgm", "rb").read()
    check(a == b, f"  merged map level {level} equals the run without crashes cell for cell")
check(lines("explore_crashed", "estimate") == lines("explore_reference", "estimate"),
      f"  all {len(lines('explore_reference', 'estimate')) - 1} poses the same to the bit: it drove the same way")
unusable = open(f"{work}/unusable.log").read()
check(re.search(r"follower: checkpoint unusable: \S+follower\.ckpt: ", unusable) is not None,
      "a follower checkpoint that is not one: an error naming it")
check(os.path.exists(f"{work}/unusable/checkpoint_follower/follower.ckpt.old") and
      os.path.exists(f"{work}/unusable/checkpoint_follower/link_queue.old/next_seq"),
      "  and it is moved aside, with the link queue beside it")
check(os.path.exists(f"{work}/unusable/report.json") and
      all(open(f"{work}/unusable/map_level_{level}.pgm", "rb").read() ==
          open(f"{work}/reference/map_level_{level}.pgm", "rb").read() for level in reference["levels_visited"]),
      "  and the run started empty makes the same maps")
print("1 passed, 0 failed" if ok else "0 passed, 1 failed")
sys.exit(0 if ok else 1)
PY
