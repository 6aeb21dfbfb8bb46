#!/usr/bin/env bash
# The leader's whole pipeline on mezzanine without ROS (mlm_leader_offline, the follower's route
# up the ramp and over the same x, y on both levels): LiDAR odometry ATE within 0.05 m per
# axis; the 2.5D map's surfaces (patches on a level or ramp) within 0.03 m RMS of the world's,
# with no cell of one level overwritten by the other; both levels found at their world height
# (within 0.05 m) and one ramp joining them at the world's 11.3 deg (within 1 deg), its
# rectangle's foot and top within 0.2 m of the world's; OM_A's occupied cells at least 95 %
# within 0.1 m of a wall on each level. Seen: ATE 0.003 / 0.003 / 0.004 m, 0.0031 m RMS,
# 0 overwrites, levels -0.001 / 2.994 m, 11.31 deg.
#   tests/leader_map_offline_test.sh <build folder>
set -euo pipefail
tool="$1/devel/lib/multilevel_mapping/mlm_leader_offline"
"${tool}" --world mezzanine --route follower 2> /dev/null \
  | /usr/bin/python3 "$(dirname "${BASH_SOURCE[0]}")/leader_map_offline_check.py"
