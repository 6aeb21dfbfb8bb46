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
export MLM_BUILD_DIR="$1"
source "$(dirname "${BASH_SOURCE[0]}")/../scripts/env.sh"
work="$(realpath -m "${MLM_BUILD_DIR}")/base_station_crash_test"  # absolute: nodes run in ROS_HOME
rm -rf "${work}"
mkdir -p "${work}"
export ROS_HOME="${work}/ros"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

source "${here}/demo_runs.sh"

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
check(kills.count("killed /base_station") == 2 and kills.count("is back") == 2,
      "the base station was killed twice and came back twice")
log = open(f"{work}/crashed.log").read()
resumes = re.findall(r"resumed from \S+ \(sim time [0-9.]+ s\) and [0-9]+ messages journaled since", log)
print("      " + "\n      ".join(resumes))
check(len(resumes) == 2, "it resumed from its checkpoint both times")
reference = runs["reference"]["robots"]["follower"]
crashed = runs["crashed"]["robots"]["follower"]
def lines(run, name):
    return open(f"{work}/{run}/trajectories/follower_{name}.tum").read().splitlines()
check(lines("crashed", "estimate") == lines("reference", "estimate"),
      f"all {len(lines('reference', 'estimate')) - 1} of the follower's poses, the same to the bit")
# What the robots send straight to the base station (ground truth, scans) while it is dead is
# lost: a frame or two each time, as the simulator waits for it 10 s per frame.
for name in ("ground_truth", "localization"):
    lost = len(lines("reference", name)) - len(lines("crashed", name))
    check(0 <= lost <= 6, f"{name}: {lost} samples lost while it was dead")
check(crashed["levels_visited"] == reference["levels_visited"], f"levels {crashed['levels_visited']}")
for level in reference["levels_visited"]:
    a = open(f"{work}/reference/map_level_{level}.pgm", "rb").read()
    b = open(f"{work}/crashed/map_level_{level}.pgm", "rb").read()
    check(a == b, f"merged map level {level} equals the run without crashes cell for cell")
def global_events(run):
    events = runs[run].get("localization", {}).get("events", [])
    return [e["at_s"] for e in events if e["kind"] == "global"]
# When the call is taken in, between which scans, varies from run to run: not the same instant.
check(len(global_events("reference")) == 1 and len(global_events("crashed")) == 1 and
      102.0 <= global_events("crashed")[0] <= 103.0,
      f"the global localization asked for at 102 s, replayed from the journal: at {global_events('crashed')} s, "
      f"without crashes at {global_events('reference')} s")
link = runs["crashed"]["link"]["follower"]
check(link["queued_at_end"] == 0, "the follower's queue is empty at the end")
def tracking_rmse(run):
    ate = runs[run]["robots"]["follower"]["localization"]["ate_rmse_m"]
    return (ate["x"] ** 2 + ate["y"] ** 2) ** 0.5
check(tracking_rmse("crashed") <= tracking_rmse("reference") + 0.05,
      f"localization ATE xy {tracking_rmse('crashed'):.3f} m, without crashes {tracking_rmse('reference'):.3f} m")
check(not os.path.exists(f"{work}/crashed/checkpoint"), "the finished run's checkpoint is removed")
unusable = open(f"{work}/unusable.log").read()
check(re.search(r"checkpoint unusable: \S+base_station\.ckpt: ", unusable) is not None,
      "a checkpoint that is not one: an error naming it")
check(os.path.exists(f"{work}/unusable/checkpoint/base_station.ckpt.old"), "  and it is moved aside")
check(os.path.exists(f"{work}/unusable/report.json") and
      open(f"{work}/unusable/map_level_0.pgm", "rb").read() == open(f"{work}/reference/map_level_0.pgm", "rb").read(),
      "  and the run started empty makes the same maps")
new_launch = open(f"{work}/new_launch.log").read()
check(re.search(r"base_station\.ckpt not resumed \(it is of another run: /run_id \S+, now \S+\)", new_launch) is not None,
      "a checkpoint of another run (/run_id) is not resumed")
check(open(f"{work}/new_launch/map_level_0.pgm", "rb").read() == open(f"{work}/reference/map_level_0.pgm", "rb").read(),
      "  and the new run makes its own maps, the same as the reference's")
print("1 passed, 0 failed" if ok else "0 passed, 1 failed")
sys.exit(0 if ok else 1)
PY
