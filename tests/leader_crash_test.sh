#!/usr/bin/env bash
# The leader killed (SIGKILL: no shutdown, no export) twice in a run, at 120 s and 250 s of sim
# time, on mezzanine with both robots' grids and poses going to the base station over the
# link. The launch restarts it; it resumes its map (LiDAR odometry with its keyframes and pose
# graph, voxel map, 2.5D surface map, level grids) from its checkpoint, replays the clouds,
# odometry and IMU journaled since, its link queue (on disk) sends what the base station has
# not acknowledged, and the simulator sends the frame it missed again. Against the same run
# without crashes: every one of the leader's poses the same to the bit, its exported 2.5D map
# the same byte for byte, the merged maps the same cell for cell, the queue empty at the end,
# no lockstep timeout waited out, the finished run's checkpoint gone. Then a run that finds a
# leader checkpoint it cannot use and, in the queue folder it is given (link_queue_dir), an old
# queue: it must say so, move both aside, start empty and map as the reference, and keep the
# queue folder it was given at the end.
#   tests/leader_crash_test.sh <build folder>
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "${here}/demo_runs.sh" "$1" leader_crash_test

run_demo reference - - world:=mezzanine leader:=true link:=true
run_demo crashed /leader/leader_node "120 250" world:=mezzanine leader:=true link:=true
mkdir -p "${work}/unusable/checkpoint_leader" "${work}/unusable_queues/leader"
echo "not a checkpoint" > "${work}/unusable/checkpoint_leader/leader.ckpt"
echo "7" > "${work}/unusable_queues/leader/next_seq"
run_demo unusable - - world:=mezzanine leader:=true link:=true link_queue_dir:="${work}/unusable_queues"

/usr/bin/python3 - "${work}" "${here}" <<'PY'
import os, re, sys
work = sys.argv[1]
sys.path.insert(0, sys.argv[2])
from demo_checks import DemoChecks
checks = DemoChecks(work)
check = checks.check
runs = {run: checks.report(run) for run in ("reference", "crashed")}
checks.kills("crashed", "/leader/leader_node", 2)
checks.resumes("crashed", r"\[leader\] resumed from \S+leader\.ckpt \(sim time [0-9.]+ s\) and [0-9]+ messages journaled since",
               2, "it resumed its map from its checkpoint both times")
estimate = checks.lines("reference", "leader", "estimate")
check(checks.lines("crashed", "leader", "estimate") == estimate,
      f"all {len(estimate) - 1} of the leader's poses, the same to the bit")
reference = runs["reference"]["robots"]
crashed = runs["crashed"]["robots"]
for robot in ("leader", "follower"):
    a, b = reference[robot]["ate_rmse_m"], crashed[robot]["ate_rmse_m"]
    check(all(abs(a[k] - b[k]) < 1e-9 for k in ("x", "y", "z")),
          f"{robot}'s ATE x/y/z {b['x']:.4f}/{b['y']:.4f}/{b['z']:.4f} m, without crashes "
          f"{a['x']:.4f}/{a['y']:.4f}/{a['z']:.4f} m")
for name in ("map_25d.ply", "map_25d.pcd"):
    same = open(f"{work}/reference/{name}", "rb").read() == open(f"{work}/crashed/{name}", "rb").read()
    check(same, f"the exported {name} is the same byte for byte")
levels = sorted(set(reference["follower"]["levels_visited"]) | set(reference["leader"]["levels_visited"]))
checks.same_maps("crashed", "reference", levels)
log = checks.text("crashed.log")
check("sent no acknowledgement" not in log, "no lockstep timeout waited out")
check(runs["crashed"]["link"]["leader"]["queued_at_end"] == 0, "the leader's queue is empty at the end")
check(not os.path.exists(f"{work}/crashed/checkpoint_leader"), "the finished run's checkpoint is removed")

checks.moved_aside("unusable", "leader", "unusable/checkpoint_leader/leader.ckpt",
                   "unusable_queues/leader", "the queue of the folder it was given")
check(os.path.isdir(f"{work}/unusable_queues/leader"), "  the folder it was given stays at the end")
report = checks.report("unusable")
check(report["link"]["leader"]["queued_at_end"] == 0, "  its queue is empty at the end")
checks.same_maps("unusable", "reference", levels, "  the run started empty: ")
estimate_unusable = checks.lines("unusable", "leader", "estimate")
check(estimate_unusable == estimate, f"  all {len(estimate) - 1} of the leader's poses the same to the bit")
checks.finish()
PY
