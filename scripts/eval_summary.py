"""Writes output/eval/summary.md from the reports of an eval run and prints it."""
import json
import sys


def fmt(value, digits=3):
    return "-" if value is None else f"{value:.{digits}f}"


def paper_cell(tables, table, keys, robot=None):
    """One table's figures as 'ours (paper)' joined by ' / ', or '-' when the run lacks it."""
    ours = tables.get(table, {})
    paper = ours.get("paper", {})
    if robot is not None:
        ours, paper = ours.get(robot, {}), paper.get(robot, {})
    if not ours:
        return "-"
    return " / ".join("{} ({})".format(fmt(ours.get(key), 1 if key == "time_min" else 3),
                                       fmt(paper.get(key), 2))
                      for key in keys.split())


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
    paper_lines = ["", "The paper's Tables 1-4 (ATE RMSE [m]; ours, then the paper's figure in "
                   "brackets). Table 1: each robot's own estimate; Tables 2-4: the base "
                   "station's localization of the leader, of the follower, and of both pooled. "
                   "Time: sim minutes each robot drove (Table 4: the sum).", "",
                   "| world | T1 leader x / y / z | T1 follower x / y / z | "
                   "T2 leader x / y / z, min | T3 follower x / y, min | T4 both x / y, min |",
                   "|---|---|---|---|---|---|"]
    event_lines = ["", "Localization events: how long the base station took to find a robot "
                   "again (within 0.25 m and 0.25 rad, held 2 s) after a global localization "
                   "or a kidnap (the simulator's `kidnap` key).", "",
                   "| world | robot | event | at [s] | found after [s] |", "|---|---|---|---|---|"]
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
        tables = report.get("paper_tables")
        if tables:
            paper_lines.append("| {} | {} | {} | {} | {} | {} |".format(
                report.get("world", "?"),
                paper_cell(tables, "table1_scan_registration_rmse_m", "x y z", "leader"),
                paper_cell(tables, "table1_scan_registration_rmse_m", "x y z", "follower"),
                paper_cell(tables, "table2_leader_localization", "x y z time_min"),
                paper_cell(tables, "table3_follower_localization", "x y time_min"),
                paper_cell(tables, "table4_multi_robot", "x y time_min")))
        for event in report.get("localization", {}).get("events", []):
            event_lines.append("| {} | {} | {} | {} | {} |".format(
                report.get("world", "?"), event["robot"], event["kind"], fmt(event["at_s"], 1),
                "never" if event["found_after_s"] is None else fmt(event["found_after_s"], 1)))
        for level, figures in sorted(report.get("map", {}).items()):
            map_lines.append("| {} | {} | {} | {} | {} |".format(
                report.get("world", "?"), level, figures["occupied_cells"],
                fmt(figures["occupied_within_0_1m_of_wall"]),
                fmt(figures["occupied_within_0_15m_of_wall"])))
    text = "\n".join(lines + map_lines + (leader_lines if len(leader_lines) > 5 else []) +
                     (paper_lines if len(paper_lines) > 5 else []) +
                     (event_lines if len(event_lines) > 5 else [])) + "\n"
    with open(out_path, "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
