"""Writes output/eval/summary.md from the reports of an eval run and prints it."""
import json
import sys


def fmt(value, digits=3):
    return "-" if value is None else f"{value:.{digits}f}"


def main(out_path, report_paths):
    lines = ["# Evaluation summary", "",
             "ATE RMSE [m] per robot and axis against the simulator's ground truth; "
             "a dash is a figure the run did not measure.", "",
             "| world | seed | robot | ATE x | ATE y | ATE z | ATE xyz | poses | levels | "
             "sim time [s] | wall time [s] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    map_lines = ["", "Share of a level map's occupied cells within 0.1 m of the world's surfaces "
                 "at the 2D LiDAR height.", "",
                 "| world | level | occupied cells | within 0.1 m | within 0.15 m |",
                 "|---|---|---|---|---|"]
    leader_lines = ["", "The leader's pipeline on each world without ROS (mlm_leader_offline, seed 1) "
                    "against the simulator's ground truth: LiDAR odometry ATE [m], floor removal "
                    "on the raw points, 2.5D surface height RMSE [m] and cross-level overwrites, "
                    "OM_A cells within 0.1 m of a wall (worst level), per-turn times [ms, median].",
                    "",
                    "| world | route | ATE x | ATE y | ATE z | floor removed | walls kept | "
                    "height RMSE | overwrites | OM_A | scan | odometry |",
                    "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for path in report_paths:
        with open(path) as f:
            report = json.load(f)
        for name, robot in sorted(report.get("robots", {}).items()):
            ate = robot.get("ate_rmse_m", {})
            lines.append("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |".format(
                report.get("world", "?"), report.get("seed", "-"), name,
                fmt(ate.get("x")), fmt(ate.get("y")), fmt(ate.get("z")), fmt(ate.get("xyz")),
                robot.get("samples", "-"),
                ",".join(str(level) for level in robot.get("levels_visited", [])) or "-",
                fmt(report.get("sim_time_s"), 1), fmt(report.get("wall_time_s"), 1)))
            mcl_block = robot.get("localization")
            if mcl_block:
                mcl = mcl_block.get("ate_rmse_m", {})
                lines.append("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |".format(
                    report.get("world", "?"), report.get("seed", "-"), name + " (MCL)",
                    fmt(mcl.get("x")), fmt(mcl.get("y")), fmt(mcl.get("z")), fmt(mcl.get("xyz")),
                    mcl_block.get("samples", "-"), "-", fmt(report.get("sim_time_s"), 1),
                    fmt(report.get("wall_time_s"), 1)))
        for route, run in sorted(report.get("leader_offline", {}).items()):
            ate = run.get("ate_rmse_m", {})
            floor = run.get("floor_removal", {})
            surface = run.get("map", {})
            om_a = [level["occupied_within_0_1m_of_wall"] for level in run.get("om_a", {}).values()]
            times = run.get("timings_ms", {})
            leader_lines.append("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |".format(
                report.get("world", "?"), route, fmt(ate.get("x")), fmt(ate.get("y")),
                fmt(ate.get("z")), fmt(floor.get("ground_removed"), 4),
                fmt(floor.get("other_kept"), 4), fmt(surface.get("surface_height_rmse_m"), 4),
                surface.get("cross_level_overwrites", "-"), fmt(min(om_a) if om_a else None),
                fmt(times.get("leader_scan", {}).get("median"), 1),
                fmt(times.get("leader_odometry", {}).get("median"), 1)))
        for level, figures in sorted(report.get("map", {}).items()):
            map_lines.append("| {} | {} | {} | {} | {} |".format(
                report.get("world", "?"), level, figures["occupied_cells"],
                fmt(figures["occupied_within_0_1m_of_wall"]),
                fmt(figures["occupied_within_0_15m_of_wall"])))
    text = "\n".join(lines + map_lines + (leader_lines if len(leader_lines) > 5 else [])) + "\n"
    with open(out_path, "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
