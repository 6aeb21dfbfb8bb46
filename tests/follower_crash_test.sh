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
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "${here}/demo_runs.sh" "$1" follower_crash_test

run_demo reference - - link:=true
run_demo crashed /follower/follower_node "105 203" link:=true
run_demo explore_reference - - link:=true world:=explore_rooms drive:=true
run_demo explore_crashed /follower/follower_node "80 170" link:=true world:=explore_rooms drive:=true
mkdir -p "${work}/unusable/checkpoint_follower/link_queue"
echo "not a checkpoint" > "${work}/unusable/checkpoint_follower/follower.ckpt"
echo "7" > "${work}/unusable/checkpoint_follower/link_queue/next_seq"
run_demo unusable - - link:=true

/usr/bin/python3 - "${work}" "${here}" <<'PY'
import os, re, sys
work = sys.argv[1]
sys.path.insert(0, sys.argv[2])
from demo_checks import DemoChecks
checks = DemoChecks(work)
check = checks.check
runs = {run: checks.report(run) for run in ("reference", "crashed")}
checks.kills("crashed", "/follower/follower_node", 2)
checks.resumes("crashed", r"\[follower\] resumed from \S+follower\.ckpt \(sim time [0-9.]+ s\) and [0-9]+ messages journaled since",
               2, "it resumed its map from its checkpoint both times")
reference = runs["reference"]["robots"]["follower"]
crashed = runs["crashed"]["robots"]["follower"]
check(crashed["levels_visited"] == reference["levels_visited"], f"levels {crashed['levels_visited']}")
checks.same_maps("crashed", "reference", reference["levels_visited"])
estimate = checks.lines("reference", "follower", "estimate")
check(checks.lines("crashed", "follower", "estimate") == estimate,
      f"all {len(estimate) - 1} of the follower's poses, the same to the bit")
def ate_xy(robot):
    ate = robot["ate_rmse_m"]
    return (ate["x"] ** 2 + ate["y"] ** 2) ** 0.5
check(abs(ate_xy(crashed) - ate_xy(reference)) < 1e-9,
      f"follower's ATE xy {ate_xy(crashed):.4f} m, without crashes {ate_xy(reference):.4f} m")
log = checks.text("crashed.log")
resends = re.findall(r"\[sim\] /follower/frame_done acknowledges again after it was gone: the frame at [0-9.]+ s goes to follower again", log)
# A follower killed after it acknowledged a frame misses the next one, which the simulator
# sends it again; one killed before that has it in its journal. Never more than once a crash.
check(len(resends) <= 2, f"the simulator sent a frame the follower missed again in {len(resends)} of the 2 crashes")
check("sent no acknowledgement" not in log, "  and waited out no lockstep timeout")
check(runs["crashed"]["link"]["follower"]["queued_at_end"] == 0, "the follower's queue is empty at the end")
check(not os.path.exists(f"{work}/crashed/checkpoint_follower"), "the finished run's checkpoint is removed")

explore = {run: checks.report(run) for run in ("explore_reference", "explore_crashed")}
checks.kills("explore_crashed", "/follower/follower_node", 2)
checks.resumes("explore_crashed", r"\[follower\] resumed from \S+follower\.ckpt", 2,
               "explore_rooms, driving itself: resumed twice")
checks.same_maps("explore_crashed", "explore_reference",
                 explore["explore_reference"]["robots"]["follower"]["levels_visited"], "  ")
explore_estimate = checks.lines("explore_reference", "follower", "estimate")
check(checks.lines("explore_crashed", "follower", "estimate") == explore_estimate,
      f"  all {len(explore_estimate) - 1} poses the same to the bit: it drove the same way")

checks.moved_aside("unusable", "follower", "unusable/checkpoint_follower/follower.ckpt",
                   "unusable/checkpoint_follower/link_queue", "the link queue beside it")
checks.report("unusable")
checks.same_maps("unusable", "reference", reference["levels_visited"], "  the run started empty: ")
checks.finish()
PY
