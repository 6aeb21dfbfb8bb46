#!/usr/bin/env bash
# The env-loader of launch/multi_machine.launch's <machine> tags: roslaunch runs it over ssh on
# each remote host as
#   env ROS_MASTER_URI=http://<master>:<port> <repo>/scripts/env_loader.sh roslaunch -c ...
# It sets up the environment there (scripts/env.sh: the Debian python first on PATH, the build
# folder's devel space; MLM_BUILD_DIR, if set, names the build folder) and the address this
# host's nodes advertise to the others, then runs the command.
#   ROS_HOSTNAME or ROS_IP set (e.g. by sshd's SetEnv or ~/.ssh/environment): kept as they are;
#   MLM_ROS_IP set: ROS_IP is that;
#   neither: ROS_IP is this host's source address towards the master (`ip route get`), else its
#   first address (`hostname -I`).
# Without one of them a node would advertise the machine's host name, which the other hosts
# may not resolve to it.
_mlm_loader_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
# shellcheck disable=SC1091
source "${_mlm_loader_dir}/env.sh"
unset _mlm_loader_dir

if [ -n "${MLM_ROS_IP:-}" ]; then
  export ROS_IP="${MLM_ROS_IP}"
elif [ -z "${ROS_IP:-}" ] && [ -z "${ROS_HOSTNAME:-}" ]; then
  _mlm_master="${ROS_MASTER_URI:-}"
  _mlm_master="${_mlm_master#*://}"
  _mlm_master="${_mlm_master%%/*}"
  _mlm_master="${_mlm_master%:*}"
  _mlm_master="${_mlm_master#[}"
  _mlm_master="${_mlm_master%]}"
  _mlm_ip=""
  if [ -n "${_mlm_master}" ]; then
    # The master's address (a name resolved first), then the source address of the route to it.
    _mlm_addr="$(getent ahosts "${_mlm_master}" 2>/dev/null | awk 'NR == 1 { print $1 }')"
    if [ -n "${_mlm_addr}" ]; then
      _mlm_ip="$(ip route get "${_mlm_addr}" 2>/dev/null |
                 awk '{ for (i = 1; i < NF; ++i) if ($i == "src") { print $(i + 1); exit } }')"
    fi
  fi
  if [ -z "${_mlm_ip}" ]; then _mlm_ip="$(hostname -I 2>/dev/null | awk '{ print $1 }')"; fi
  if [ -n "${_mlm_ip}" ]; then export ROS_IP="${_mlm_ip}"; fi
  unset _mlm_master _mlm_addr _mlm_ip
fi
exec "$@"
