# Sourced by the other scripts: the Debian python (the one with the ROS modules) first on PATH,
# the build folder, and the devel space once it exists.
export PATH="/usr/bin:${PATH}"
MLM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export MLM_ROOT
export MLM_BUILD_DIR="${MLM_BUILD_DIR:-${MLM_ROOT}/build}"
if [ -f "${MLM_BUILD_DIR}/devel/setup.bash" ]; then
  # The catkin setup scripts read unset variables: not under `set -u`.
  _mlm_flags="$-"
  set +u
  # shellcheck disable=SC1091
  source "${MLM_BUILD_DIR}/devel/setup.bash"
  case "${_mlm_flags}" in *u*) set -u ;; esac
  unset _mlm_flags
fi
# The devel space's Python messages (the rostest checkers import them). catkin freezes
# PYTHONPATH into the environment of every ctest at the first configure, when a fresh clone has
# no devel space to source yet: so it is set here, before that, too.
case ":${PYTHONPATH:-}:" in
  *":${MLM_BUILD_DIR}/devel/lib/python3/dist-packages:"*) ;;
  *) export PYTHONPATH="${MLM_BUILD_DIR}/devel/lib/python3/dist-packages${PYTHONPATH:+:${PYTHONPATH}}" ;;
esac
