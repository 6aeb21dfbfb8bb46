#!/usr/bin/env bash
# Runs every built-in world (or the given ones: names or world files) with fixed seeds and
# writes output/eval/<world>/report.json and output/eval/summary.md.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
SEED="${SEED:-1}"
worlds=("$@")
if [ ${#worlds[@]} -eq 0 ]; then
  for f in "${MLM_ROOT}"/sim/worlds/*.yaml; do worlds+=("$(basename "${f}" .yaml)"); done
fi
eval_dir="${MLM_ROOT}/output/eval"
mkdir -p "${eval_dir}"
reports=()
status=0
for world in "${worlds[@]}"; do
  name="$(basename "${world}" .yaml)"
  echo "eval: ${name}"
  if "${MLM_ROOT}/scripts/demo.sh" "${world}" "${SEED}" "${eval_dir}/${name}"; then
    reports+=("${eval_dir}/${name}/report.json")
  else
    echo "eval: ${name} failed" >&2
    status=1
  fi
done
[ ${#reports[@]} -gt 0 ] && /usr/bin/python3 "${MLM_ROOT}/scripts/eval_summary.py" \
  "${eval_dir}/summary.md" "${reports[@]}"
exit "${status}"
