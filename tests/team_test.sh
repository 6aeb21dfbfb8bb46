#!/usr/bin/env bash
# The demo of a team through scripts/demo.sh, which writes its launch file with
# scripts/team_launch.py: the base station, given no list, discovers the robots from their
# announcements and localizes every one within the base station's figures (ATE RMSE at most
# 5 cm in x and y); the merged maps lie on the walls, the report has the base station's CPU
# time per robot, and no two followers were sent to the same ramp (every ramp goal sent lies at
# another ramp of the world).
#   four_robots (the default; ctest team_test): also each robot's own ATE RMSE x, y at most
#     3 cm for the followers, 5 cm in x, y, z for the leader, and follower_1 and leader_1 reach
#     all four levels.
#   eight_robots (ctest team_eight_test): also its wall time against real time, printed.
#   tests/team_test.sh <build folder> [four_robots|eight_robots]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export MLM_BUILD_DIR="$1"
world="${2:-four_robots}"
source "${here}/../scripts/env.sh"
work="$(realpath -m "${MLM_BUILD_DIR}")/team_test_${world}"
rm -rf "${work}"
mkdir -p "${work}"
started=$(date +%s)
timeout 1200 bash "${here}/../scripts/demo.sh" "${world}" 1 "${work}/${world}" > "${work}/demo.out" 2>&1 || true
wall_s=$(( $(date +%s) - started ))
cat "${work}/demo.out" | grep -v -E "^\[|^ *at line|^Warning" | tail -30

/usr/bin/python3 - "${work}" "${here}" "${world}" "${wall_s}" <<'PY'
import math, re, sys
work, world, wall_s = sys.argv[1], sys.argv[3], float(sys.argv[4])
sys.path.insert(0, sys.argv[2])
from demo_checks import DemoChecks
checks = DemoChecks(work)
check = checks.check
report = checks.report(world)
robots = report["robots"]
expected = {"four_robots": ["follower_1", "follower_2", "follower_3", "leader_1"],
            "eight_robots": [f"follower_{i}" for i in range(1, 7)] + ["leader_1", "leader_2"]}[world]
check(sorted(robots) == expected, f"robots {sorted(robots)}")
sim_s = report["sim_time_s"]
check(abs(sim_s - 285.9) < 0.2, f"the run went to its end: {sim_s:.1f} s of sim time")
print(f"      {sim_s:.1f} s of sim time in {wall_s:.0f} s wall time, demo included: "
      f"{sim_s / wall_s:.2f} times real time")
for name, robot in sorted(robots.items()):
    ate, mcl = robot["ate_rmse_m"], robot["localization"]["ate_rmse_m"]
    leader = name.startswith("leader")
    own = f"{name}'s own ATE RMSE x/y/z {ate['x']:.4f}/{ate['y']:.4f}/{ate['z']:.4f} m"
    if world == "four_robots":
        own_limit = 0.05 if leader else 0.03
        axes = ("x", "y", "z") if leader else ("x", "y")
        check(all(ate[a] <= own_limit for a in axes), f"{own} (at most {own_limit} in {'/'.join(axes)})")
    else:
        print("      " + own)
    check(mcl["x"] <= 0.05 and mcl["y"] <= 0.05,
          f"{name}'s localization ATE RMSE x/y/z {mcl['x']:.4f}/{mcl['y']:.4f}/{mcl['z']:.4f} m (at most 0.05 in x/y)")
    check(robot["samples"] >= 0.99 * sim_s * 10, f"{name}: {robot['samples']} poses")
if world == "four_robots":
    for name in ("follower_1", "leader_1"):
        check(robots[name]["levels_visited"] == [0, 1, 2, 3], f"{name} visited levels {robots[name]['levels_visited']}")
for level, figures in sorted(report.get("map", {}).items()):
    check(figures["occupied_within_0_1m_of_wall"] >= 0.95,
          f"merged map level {level}: {100 * figures['occupied_within_0_1m_of_wall']:.1f} % of "
          f"{figures['occupied_cells']} occupied cells within 0.1 m of a wall")
check(len(report.get("map", {})) == 4, f"{len(report.get('map', {}))} merged levels")
cpu = report.get("base_station_cpu", {})
check(cpu.get("robots") == len(expected) and cpu.get("cpu_s", 0) > 0 and cpu.get("per_robot_per_sim_s", 0) > 0,
      f"base station CPU {cpu.get('cpu_s', 0):.1f} s for {cpu.get('robots')} robots: "
      f"{1000 * cpu.get('per_robot_per_sim_s', 0):.1f} ms per robot per second of sim time")

log = open(f"{work}/{world}/roslaunch.log").read()
# The launch lists no robots: the base station took each in from its announcement.
joined = dict(re.findall(r"base_station: (\w+) joined the team \((leader|follower), localized", log))
check(joined == {r: "leader" if r.startswith("leader") else "follower" for r in expected},
      f"discovered and localized: {joined}")

# The ramp goals sent, in map: (follower, x, y, z).
sent = [(m.group(1), float(m.group(2)), float(m.group(3)), float(m.group(4))) for m in re.finditer(
    r"ramp entrance \(\S+, \S+\) sent to (\w+) as \(\S+, \S+\) in \S+, \((\S+), (\S+), (\S+)\) in map", log)]
print("      ramp goals sent: " + ", ".join(f"{f} ({x:.1f}, {y:.1f}, {z:.1f})" for f, x, y, z in sent))
check(len(sent) >= 3, f"{len(sent)} ramp goals sent (the leaders find four ramps)")
check(len({f for f, *_ in sent[:3]}) == min(3, len(sent)), "the first three went to three followers")
world_ramps = [((6, 9.46), (6, 14)), ((34, 7.19), (34, 14)), ((9.19, 18), (16, 18)), ((28.54, 18), (24, 18))]
def ramp_of(x, y):
    """The world ramp whose centre line passes within 1 m of (x, y), or None."""
    for i, ((ax, ay), (bx, by)) in enumerate(world_ramps):
        dx, dy = bx - ax, by - ay
        t = max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)))
        if math.hypot(x - ax - t * dx, y - ay - t * dy) <= 1.0:
            return i
    return None
ramps = [ramp_of(x, y) for _, x, y, _ in sent]
check(None not in ramps, f"every goal is at a ramp of the world: {ramps}")
check(len(set(ramps)) == len(ramps), "no ramp was sent twice (to two followers)")
checks.finish()
PY
