#!/usr/bin/env bash
# Configures (once) and builds the package into build/, devel space in build/devel.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
JOBS="${JOBS:-$(nproc)}"
if [ ! -f "${MLM_BUILD_DIR}/CMakeCache.txt" ]; then
  cmake -S "${MLM_ROOT}" -B "${MLM_BUILD_DIR}" -DCMAKE_BUILD_TYPE=Release \
    -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON
fi
cmake --build "${MLM_BUILD_DIR}" -- -j"${JOBS}"
