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
    else:
        # The rectangle the base station changes level through: the world's foot (27, 15), top
        # (12, 15), 1.6 m wide.
        ramp = ramps[0]
        foot = math.dist(ramp["foot_xy"], (27.0, 15.0))
        top = math.dist(ramp["top_xy"], (12.0, 15.0))
        if foot > 0.2 or top > 0.2 or not -0.1 <= ramp["width_m"] - 1.6 <= 0.25:
            problems.append(f"ramp rectangle foot {ramp['foot_xy']} top {ramp['top_xy']} width "
                            f"{ramp['width_m']}: not the world's (27, 15) (12, 15) 1.6 m")
    om_a = {level: grid["occupied_within_0_1m_of_wall"] for level, grid in report["om_a"].items()}
    for level, share in om_a.items():
        if share < 0.95:
            problems.append(f"OM_A level {level}: {share:.3f} of occupied cells near a wall < 0.95")
    print(f"ATE {ate['x']:.4f} / {ate['y']:.4f} / {ate['z']:.4f} m; surface RMSE {rmse:.4f} m, "
          f"{overwrites} overwrites; levels {[round(l['height_m'], 3) for l in levels]} m; "
          f"ramps {[round(r['slope_deg'], 2) for r in ramps]} deg; OM_A near walls {om_a}")
    if problems:
        sys.exit("leader_map_offline_test: " + "; ".join(problems))
    print("leader_map_offline_test: passed")


if __name__ == "__main__":
    main()
