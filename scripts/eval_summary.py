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
        for level, figures in sorted(report.get("map", {}).items()):
            map_lines.append("| {} | {} | {} | {} | {} |".format(
                report.get("world", "?"), level, figures["occupied_cells"],
                fmt(figures["occupied_within_0_1m_of_wall"]),
                fmt(figures["occupied_within_0_15m_of_wall"])))
    text = "\n".join(lines + map_lines) + "\n"
    with open(out_path, "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
