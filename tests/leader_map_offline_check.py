#!/usr/bin/python3
"""Checks the JSON of mlm_leader_offline on mezzanine (stdin); see leader_map_offline_test.sh."""
import json
import math
import sys


def main():
    report = json.load(sys.stdin)
    problems = []
    ate = report["ate_rmse_m"]
    for axis in "xyz":
        if ate[axis] > 0.05:
            problems.append(f"ATE {axis} {ate[axis]:.3f} m exceeds 0.05 m")
    surface = report["map"]
    rmse = surface.get("surface_height_rmse_m", math.inf)
    overwrites = surface["cross_level_overwrites"]
    if not rmse <= 0.03:
        problems.append(f"surface height RMSE {rmse} m exceeds 0.03 m")
    if overwrites != 0:
        problems.append(f"{overwrites} cross-level overwrites")
    levels = report["surface_levels"]
    matched = sorted(level["world_level"] for level in levels if level["world_level"] is not None)
    if len(levels) != 2 or matched != [0, 1]:
        problems.append(f"levels {levels} are not the world's levels 0 and 1")
    ramps = report["surface_ramps"]
    slope_deg = math.degrees(math.atan(3.0 / 15.0))
    if len(ramps) != 1 or abs(ramps[0]["slope_deg"] - slope_deg) > 1.0:
        problems.append(f"ramps {ramps}: expected one of {slope_deg:.1f} deg")
    print(f"ATE {ate['x']:.4f} / {ate['y']:.4f} / {ate['z']:.4f} m; surface RMSE {rmse:.4f} m, "
          f"{overwrites} overwrites; levels {[round(l['height_m'], 3) for l in levels]} m; "
          f"ramps {[round(r['slope_deg'], 2) for r in ramps]} deg")
    if problems:
        sys.exit("leader_map_offline_test: " + "; ".join(problems))
    print("leader_map_offline_test: passed")


if __name__ == "__main__":
    main()
