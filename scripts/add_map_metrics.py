"""Adds the map figures of mlm_evaluate_maps (JSON on stdin) to a run's report.json as `map`."""
import json
import os
import sys


def main(report_path):
    metrics = json.load(sys.stdin)
    with open(report_path) as f:
        report = json.load(f)
    report["map"] = metrics
    partial = report_path + ".partial"
    with open(partial, "w") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
    os.replace(partial, report_path)


if __name__ == "__main__":
    main(sys.argv[1])
