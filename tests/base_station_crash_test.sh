#!/usr/bin/env bash
# The base station killed (SIGKILL: no shutdown, no export) twice in a run, at 105 s and 203 s
# of sim time, on two_level_ramp with the follower's grids and poses over the lossy link. The
# launch restarts it; it resumes from its checkpoint and replays the inputs journaled since.
# Against the same run without crashes: the merged maps must be the same cell for cell, every
# pose over the link there, the link's queue empty, and the localization's ATE within 5 cm. Both
# runs ask for a global localization of the follower at 102 s, between the checkpoint at 100 s
# and the kill at 105 s: the journal must replay that call too.
# Then runs that find an unusable checkpoint, and one of another run (/run_id): each must say
# so, move it aside and start empty.
#   tests/base_station_crash_test.sh <build folder>
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "${here}/demo_runs.sh" "$1" base_station_crash_test

# While the reference runs, keep a copy of its checkpoint: a valid one, of another run.
( while [ ! -f "${work}/reference/report.json" ]; do
    cp "${work}/reference/checkpoint/base_station.ckpt" "${work}/other_run.ckpt" 2>/dev/null || true
    sleep 0.5
  done ) &
copier=$!
DEMO_CALL="/follower/global_localization 102" run_demo reference - - link:=true
wait "${copier}" || true
DEMO_CALL="/follower/global_localization 102" run_demo crashed /base_station "105 203" link:=true
# A new launch (another ROS master, so another /run_id) must not resume the last run.
mkdir -p "${work}/new_launch/checkpoint"
cp "${work}/other_run.ckpt" "${work}/new_launch/checkpoint/base_station.ckpt"
run_demo new_launch - - link:=true
# A run that finds a checkpoint it cannot use (here: not one at all) moves it aside and starts empty.
mkdir -p "${work}/unusable/checkpoint"
echo "not a checkpoint" > "${work}/unusable/checkpoint/base_station.ckpt"
run_demo unusable - - link:=true

/usr/bin/python3 - "${work}" "${here}" <<'PY'
import os, re, sys
work = sys.argv[1]
sys.path.insert(0, sys.argv[2])
from demo_checks import DemoChecks
checks = DemoChecks(work)
check = checks.check
runs = {run: checks.report(run) for run in ("reference", "crashed")}
checks.kills("crashed", "/base_station", 2)
checks.resumes("crashed", r"resumed from \S+ \(sim time [0-9.]+ s\) and [0-9]+ messages journaled since", 2,
               "it resumed from its checkpoint both times")
reference = runs["reference"]["robots"]["follower"]
crashed = runs["crashed"]["robots"]["follower"]
lines = lambda run, name: checks.lines(run, "follower", name)
check(lines("crashed", "estimate") == lines("reference", "estimate"),
      f"all {len(lines('reference', 'estimate')) - 1} of the follower's poses, the same to the bit")
# What the robots send straight to the base station (ground truth, scans) while it is dead is
# lost: a frame or two each time, as the simulator waits for it 10 s per frame. Nothing else
# may differ, but for the first second: whether the first scans find a map varies with how
# fast the nodes start.
for name in ("ground_truth", "localization"):
    stamps = {run: {float(line.split()[0]) for line in lines(run, name)[1:]} for run in ("reference", "crashed")}
    lost = stamps["reference"] - stamps["crashed"]
    extra = stamps["crashed"] - stamps["reference"]
    check(len(lost) <= 6 and all(t < 1.0 for t in extra),
          f"{name}: {len(lost)} samples lost while it was dead, at {sorted(lost)} s"
          + (f"; {len(extra)} more at the start" if extra else ""))
check(crashed["levels_visited"] == reference["levels_visited"], f"levels {crashed['levels_visited']}")
checks.same_maps("crashed", "reference", reference["levels_visited"])
def global_events(run):
    events = runs[run].get("localization", {}).get("events", [])
    return [e["at_s"] for e in events if e["kind"] == "global"]
# When the call is taken in, between which scans, varies from run to run: not the same instant.
check(len(global_events("reference")) == 1 and len(global_events("crashed")) == 1 and
      102.0 <= global_events("crashed")[0] <= 103.0,
      f"the global localization asked for at 102 s, replayed from the journal: at {global_events('crashed')} s, "
      f"without crashes at {global_events('reference')} s")
check(runs["crashed"]["link"]["follower"]["queued_at_end"] == 0, "the follower's queue is empty at the end")
def tracking_rmse(run):
    ate = runs[run]["robots"]["follower"]["localization"]["ate_rmse_m"]
    return (ate["x"] ** 2 + ate["y"] ** 2) ** 0.5
check(tracking_rmse("crashed") <= tracking_rmse("reference") + 0.05,
      f"localization ATE xy {tracking_rmse('crashed'):.3f} m, without crashes {tracking_rmse('reference'):.3f} m")
check(not os.path.exists(f"{work}/crashed/checkpoint"), "the finished run's checkpoint is removed")
unusable = checks.text("unusable.log")
check(re.search(r"checkpoint unusable: \S+base_station\.ckpt: ", unusable) is not None,
      "a checkpoint that is not one: an error naming it")
check(os.path.exists(f"{work}/unusable/checkpoint/base_station.ckpt.old"), "  and it is moved aside")
checks.report("unusable")
checks.same_maps("unusable", "reference", [0], "  the run started empty: ")
new_launch = checks.text("new_launch.log")
check(re.search(r"base_station\.ckpt not resumed \(it is of another run: /run_id \S+, now \S+\)", new_launch) is not None,
      "a checkpoint of another run (/run_id) is not resumed")
checks.report("new_launch")
checks.same_maps("new_launch", "reference", [0], "  the new run makes its own maps: ")
checks.finish()
PY
