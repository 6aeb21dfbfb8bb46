"""Prints a run's report.json as a short results table, and the files the run wrote."""
import json
import os
import sys


def main(path):
    with open(path) as f:
        report = json.load(f)
    folder = os.path.dirname(os.path.abspath(path))
    print(f"\nworld {report.get('world', '?')}, seed {report.get('seed', '?')}: "
          f"{report.get('sim_time_s', float('nan')):.1f} s simulated in "
          f"{report.get('wall_time_s', float('nan')):.1f} s wall time")
    cpu = report.get("base_station_cpu")
    if cpu and "per_robot_per_sim_s" in cpu:
        print(f"base station: {cpu['cpu_s']:.1f} s CPU for {cpu['robots']} robots, "
              f"{1000 * cpu['per_robot_per_sim_s']:.1f} ms per robot per second of sim time")
    print(f"{'robot':<12} {'ATE x [m]':>10} {'ATE y [m]':>10} {'ATE z [m]':>10} "
          f"{'ATE xyz [m]':>12} {'poses':>7} {'levels':>8} {'kB sent':>9}")
    for name, robot in sorted(report.get("robots", {}).items()):
        ate = robot.get("ate_rmse_m", {})
        cell = lambda key: f"{ate[key]:.3f}" if key in ate else "-"
        levels = ",".join(str(level) for level in robot.get("levels_visited", []))
        sent = report.get("bytes_sent", {}).get(name)
        print(f"{name:<12} {cell('x'):>10} {cell('y'):>10} {cell('z'):>10} {cell('xyz'):>12} "
              f"{robot.get('samples', '-'):>7} {levels:>8} "
              f"{(f'{sent / 1000:.0f}' if sent is not None else '-'):>9}")
        # The base station's Monte Carlo localization of the robot in the merged map.
        localization = robot.get("localization")
        if localization:
            mcl = localization.get("ate_rmse_m", {})
            mcell = lambda key: f"{mcl[key]:.3f}" if key in mcl else "-"
            label = f"{name} (MCL)"
            print(f"{label:<12} {mcell('x'):>10} {mcell('y'):>10} {mcell('z'):>10} "
                  f"{mcell('xyz'):>12} {localization.get('samples', '-'):>7}")
    for event in report.get("localization", {}).get("events", []):
        found = event["found_after_s"]
        print(f"localization: {event['robot']} {event['kind']} at {event['at_s']:.1f} s, found "
              + ("never" if found is None else f"after {found:.1f} s"))
    for level, figures in sorted(report.get("map", {}).items()):
        print(f"map level {level}: {figures['occupied_cells']} occupied cells, "
              f"{100 * figures['occupied_within_0_1m_of_wall']:.1f} % within 0.1 m and "
              f"{100 * figures['occupied_within_0_15m_of_wall']:.1f} % within 0.15 m of a wall")
    for module, stats in sorted(report.get("timings_ms", {}).items()):
        print(f"timing {module}: median {stats['median']:.2f} ms, p99 {stats['p99']:.2f} ms "
              f"over {stats.get('count', '?')}")
    print(f"\noutputs in {folder}:")
    for root, _, files in sorted(os.walk(folder)):
        if os.path.basename(root) == "ros" or "/ros/" in root:
            continue
        for name in sorted(files):
            print("  " + os.path.relpath(os.path.join(root, name), folder))


if __name__ == "__main__":
    main(sys.argv[1])
