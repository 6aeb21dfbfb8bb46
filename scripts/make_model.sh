#!/usr/bin/env bash
# make model: regenerates the ramp detector's data and retrains it (models/ramp_detector.md).
#   1. renders the training worlds (seeds 0-11999, 8 views each) and the validation worlds
#      (100000-100049, 16 views each) into build/ramp_data/ (mlm_ramp_dataset);
#   2. trains with PyTorch from Debian (installs python3-torch and python3-onnx if missing) and
#      writes models/ramp_detector.onnx, its OpenCV check files and ramp_detector_training.json;
#   3. scores it through OpenCV on the held-out test worlds (200000-200099) and on the
#      four_ramps leader route: models/ramp_detector_eval.json.
# EPOCHS=14 by default. About 95 min on the 2-core development machine.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
"${MLM_ROOT}/scripts/install_deps.sh" --model
bin="${MLM_BUILD_DIR}/devel/lib/multilevel_mapping"
data="${MLM_BUILD_DIR}/ramp_data"
rm -rf "${data}"
"${bin}/mlm_ramp_dataset" --out "${data}/train" --first-seed 0 --worlds 12000 --views 8
"${bin}/mlm_ramp_dataset" --out "${data}/val" --first-seed 100000 --worlds 50 --views 16
/usr/bin/python3 "${MLM_ROOT}/models/train_ramp_detector.py" --train "${data}/train" \
  --val "${data}/val" --out "${MLM_ROOT}/models" --epochs "${EPOCHS:-14}"
"${MLM_ROOT}/scripts/eval_ramp_detector.sh" "${MLM_ROOT}/models/ramp_detector_eval.json"
