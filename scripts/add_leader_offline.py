"""Adds the figures of mlm_leader_offline (JSON on stdin) to a run's report.json as
`leader_offline.<route>`: the leader's pipeline on the same world without ROS, measured against
the simulator's ground truth (floor removal, 2.5D map, OM_A, ATE, stage times)."""
import json
import os
import sys


def main(report_path):
    figures = json.load(sys.stdin)
    with open(report_path) as f:
        report = json.load(f)
    report.setdefault("leader_offline", {})[figures["route"]] = figures
    partial = report_path + ".partial"
    with open(partial, "w") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
    os.replace(partial, report_path)


if __name__ == "__main__":
    main(sys.argv[1])
