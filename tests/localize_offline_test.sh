#!/usr/bin/env bash
# The base station's localizer on two_level_ramp without ROS (mlm_localize_offline): tracking
# from the start pose within 0.05 m RMSE in x and in y, and every global localization and
# every kidnap (a belief displaced 3-8 m) found within 30 s of sim time. Seen: 0.018 / 0.018 m,
# 5 of 5 and 5 of 5 (found within 1.5 s).
#   tests/localize_offline_test.sh <build folder>
set -euo pipefail
tool="$1/devel/lib/multilevel_mapping/mlm_localize_offline"
out=$("${tool}" --world two_level_ramp --starts 3 --kidnaps 3)
echo "${out}"
echo "${out}" | /usr/bin/python3 -c '
import re, sys
text = sys.stdin.read()
x, y = map(float, re.search(r"tracking ATE RMSE \[m\]: x (\S+) y (\S+)", text).groups())
problems = []
if x > 0.05 or y > 0.05:
    problems.append(f"tracking ATE {x:.3f} / {y:.3f} m exceeds 0.05 m")
for what in ("global localization", "kidnap recovery"):
    found, total = map(int, re.search(what + r": (\d+) of (\d+) found within 30 s", text).groups())
    if found != total or total == 0:
        problems.append(f"{what}: {found} of {total} found within 30 s")
if problems:
    sys.exit("localize_offline_test: " + "; ".join(problems))
print("localize_offline_test: passed")
'
