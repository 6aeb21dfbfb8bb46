#!/usr/bin/env bash
# launch/multi_machine.launch across three hosts: the base (ROS master, roslaunch, simulator,
# base station), the leader and the follower, each in a network namespace of its own on a
# private /24 that the test sets up (a bridge in a fourth namespace, a veth to each host), with
# an sshd on each robot host (keys generated here) for roslaunch to start its part there.
# Once the run is under way (60 s of sim time) the follower host's link goes down for 30 s
# (`ip link set down`), then comes back. The simulator (lockstep, lockstep_timeout_s raised to
# 120 s) must stand still while it waits for the follower, never time out, and go on once the
# link is back. Against the same world and seed run on one machine (demo.launch, the same
# lockstep timeout): the same report.json figures of both robots, every pose of both the same
# to the bit, the merged maps the same cell for cell, the leader's 2.5D map the same byte for
# byte: nothing lost. Needs root, `ip netns`, /usr/sbin/sshd (openssh-server) and paramiko;
# without them it says why and exits 77 (skipped).
#   tests/multi_machine_test.sh <build folder>
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export PATH="/usr/bin:/usr/sbin:/sbin:${PATH}"
test_start=${SECONDS}

skip() { echo "multi_machine_test: skipped: $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "not root (network namespaces need it)"
[ -x /usr/sbin/sshd ] || skip "/usr/sbin/sshd is missing (apt-get install openssh-server)"
command -v ssh-keygen >/dev/null || skip "ssh-keygen is missing (apt-get install openssh-client)"
/usr/bin/python3 -c 'import paramiko' 2>/dev/null || skip "python3-paramiko is missing (roslaunch's ssh)"
probe="mlm_probe_$$"
ip netns add "${probe}" 2>/dev/null || skip "ip netns add fails here"
ip netns exec "${probe}" true 2>/dev/null || { ip netns delete "${probe}" 2>/dev/null || true; skip "ip netns exec fails here"; }
ip netns delete "${probe}"

source "${here}/demo_runs.sh" "$1" multi_machine_test
tmp="${work}/hosts"  # keys, sshd configs and logs, the ssh client's HOME
mkdir -p "${tmp}/home/.ssh"
chmod 700 "${tmp}" "${tmp}/home" "${tmp}/home/.ssh"

# The binaries under test, to tell a build that changed under the runs
build_stamp() { stat -c '%n %Y' "${MLM_BUILD_DIR}"/devel/lib/multilevel_mapping/* 2>/dev/null | sort; }
build_at_start="$(build_stamp)"

lockstep_timeout_s=120
cut_at_sim_s=60
cut_s=30
net=10.213.77  # private to the namespaces: nothing outside them sees it
hub="mlm_hub_$$"
hosts=(base leader follower)
declare -A ns addr
ns[base]="mlm_base_$$";         addr[base]="${net}.1"
ns[leader]="mlm_leader_$$";     addr[leader]="${net}.2"
ns[follower]="mlm_follower_$$"; addr[follower]="${net}.3"
master_port=11311  # the base namespace's own: nothing else listens there

cleanup() {
  local n pid
  set +e
  # Everything started in the namespaces (sshd, the remote roslaunch children and their
  # nodes, roslaunch and the master in base), by pid; then the namespaces, their veths and
  # the bridge with them.
  for n in "${ns[base]}" "${ns[leader]}" "${ns[follower]}" "${hub}"; do
    for pid in $(ip netns pids "${n}" 2>/dev/null); do kill -TERM "${pid}" 2>/dev/null; done
  done
  sleep 2
  for n in "${ns[base]}" "${ns[leader]}" "${ns[follower]}" "${hub}"; do
    for pid in $(ip netns pids "${n}" 2>/dev/null); do kill -KILL "${pid}" 2>/dev/null; done
    ip netns delete "${n}" 2>/dev/null
  done
}
trap cleanup EXIT

# --- the network: a bridge in ${hub}, a veth from it to eth0 of each host ---
ip netns add "${hub}"
ip -n "${hub}" link set lo up
ip -n "${hub}" link add br0 type bridge
ip -n "${hub}" link set br0 up
for h in "${hosts[@]}"; do
  ip netns add "${ns[$h]}"
  ip -n "${ns[$h]}" link set lo up
  ip -n "${hub}" link add "to_${h}" type veth peer name eth0 netns "${ns[$h]}"
  ip -n "${hub}" link set "to_${h}" master br0
  ip -n "${hub}" link set "to_${h}" up
  ip -n "${ns[$h]}" addr add "${addr[$h]}/24" dev eth0
  ip -n "${ns[$h]}" link set eth0 up
done

# --- ssh: a host key and a client key made here; an sshd on each robot host ---
ssh-keygen -q -t ed25519 -N '' -f "${tmp}/host_key" -C "mlm test host"
ssh-keygen -q -t rsa -b 3072 -m PEM -N '' -f "${tmp}/home/.ssh/id_rsa" -C "mlm test client"
cp "${tmp}/home/.ssh/id_rsa.pub" "${tmp}/authorized_keys"
: > "${tmp}/home/.ssh/known_hosts"
mkdir -p /run/sshd  # sshd's privilege separation folder (the ssh service makes it at boot)
declare -A sshd_pid
for h in leader follower; do
  echo "${addr[$h]} $(cut -d' ' -f1,2 "${tmp}/host_key.pub")" >> "${tmp}/home/.ssh/known_hosts"
  mkdir -p "${work}/ros_${h}"
  cat > "${tmp}/sshd_${h}.conf" <<EOF
ListenAddress ${addr[$h]}:22
HostKey ${tmp}/host_key
PidFile ${tmp}/sshd_${h}.pid
AuthorizedKeysFile ${tmp}/authorized_keys
PermitRootLogin prohibit-password
PubkeyAuthentication yes
PasswordAuthentication no
KbdInteractiveAuthentication no
UsePAM no
StrictModes no
X11Forwarding no
PrintMotd no
# The remote roslaunch's logs in the test's work folder, the build under test
SetEnv ROS_HOME=${work}/ros_${h} MLM_BUILD_DIR=${MLM_BUILD_DIR}
EOF
  ip netns exec "${ns[$h]}" /usr/sbin/sshd -D -f "${tmp}/sshd_${h}.conf" -E "${tmp}/sshd_${h}.log" &
  sshd_pid[$h]=$!
done
# Each robot host's sshd, reached from the base host over the bridge
for h in leader follower; do
  up=""
  for _ in $(seq 50); do
    if ip netns exec "${ns[base]}" bash -c "exec 3<>/dev/tcp/${addr[$h]}/22" 2>/dev/null; then up=1; break; fi
    sleep 0.2
  done
  [ -n "${up}" ] ||
    { echo "FAIL: the base host reaches no sshd on the ${h} host at ${addr[$h]}:22"; cat "${tmp}/sshd_${h}.log"; exit 1; }
done

# roslaunch's way in: paramiko with ${tmp}/home/.ssh (the key, known_hosts), from the base host
for h in leader follower; do
  ip netns exec "${ns[base]}" env -u SSH_AUTH_SOCK HOME="${tmp}/home" /usr/bin/python3 - "${addr[$h]}" <<'PY' ||
import sys, time, paramiko
for attempt in range(20):
    try:
        client = paramiko.SSHClient()
        client.load_system_host_keys()
        client.connect(sys.argv[1], 22, "root", timeout=10)
        _, out, _ = client.exec_command("echo ok")
        answer = out.read().decode().strip()
        client.close()
        if answer == "ok":
            sys.exit(0)
        error = f"answered {answer!r}"
    except Exception as e:  # a refused or unreachable port, a key or host key problem
        error = repr(e)
    time.sleep(0.5)
print(f"FAIL: ssh (paramiko) root@{sys.argv[1]}: {error}")
sys.exit(1)
PY
    { cat "${tmp}/sshd_${h}.log"; exit 1; }
done

# --- the run across the three hosts, roslaunch and the master on the base host ---
in_base() {
  ip netns exec "${ns[base]}" env -u SSH_AUTH_SOCK HOME="${tmp}/home" ROS_IP="${addr[base]}" \
    ROS_MASTER_URI="http://${addr[base]}:${master_port}" ROS_HOME="${work}/ros_base" "$@"
}
echo "multi_machine_test: run across three hosts (multi_machine.launch) ..."
run_start=${SECONDS}
in_base timeout 900 roslaunch -p "${master_port}" multilevel_mapping multi_machine.launch \
  base_address:="${addr[base]}" leader_address:="${addr[leader]}" follower_address:="${addr[follower]}" \
  user:=root lockstep_timeout_s:="${lockstep_timeout_s}" world:=mezzanine leader:=true link:=true \
  output_dir:="${work}/multi" > "${work}/multi.log" 2>&1 &
launch_pid=$!

# Wait for cut_at_sim_s of sim time on the simulator's /clock (its log comes in blocks).
reached=""
while kill -0 "${launch_pid}" 2>/dev/null && [ $((SECONDS - run_start)) -lt 600 ]; do
  t=$(in_base timeout 10 rostopic echo -n1 /clock 2>/dev/null |
      awk '/ secs:/ { s = $2 } /nsecs:/ { n = $2 } END { if (s != "") printf "%.1f\n", s + n / 1e9 }' || true)
  if [ -n "${t}" ] && awk -v t="${t}" -v at="${cut_at_sim_s}" 'BEGIN { exit !(t >= at) }'; then
    reached="${t}"
    break
  fi
  sleep 1
done
{
  echo "reached=${reached}"
  # Which host each node runs on: the processes in each namespace
  for h in "${hosts[@]}"; do
    echo "processes_${h}=$(for pid in $(ip netns pids "${ns[$h]}"); do cat "/proc/${pid}/comm" 2>/dev/null; done | sort -u | tr '\n' ' ')"
  done
} > "${work}/cut.txt"
if [ -n "${reached}" ]; then
  ip -n "${ns[follower]}" link set eth0 down
  cut_start=$(date +%s.%N)
  echo "multi_machine_test: the follower host's link down after ${reached} s of sim time"
  sleep "${cut_s}"
  ip -n "${ns[follower]}" link set eth0 up
  cut_end=$(date +%s.%N)
  # Down took the subnet's route with it (the address stays); up brings it back: make sure.
  ip -n "${ns[follower]}" addr show dev eth0 | grep -q "inet ${addr[follower]}/24" ||
    ip -n "${ns[follower]}" addr add "${addr[follower]}/24" dev eth0
  for _ in $(seq 50); do
    ip -n "${ns[follower]}" route show | grep -q "^${net}.0/24" && break
    sleep 0.1
  done
  ip -n "${ns[follower]}" route show | grep -q "^${net}.0/24" ||
    ip -n "${ns[follower]}" route add "${net}.0/24" dev eth0
  echo "multi_machine_test: and up again"
  { echo "cut_start=${cut_start}"; echo "cut_end=${cut_end}"; } >> "${work}/cut.txt"
fi
wait "${launch_pid}" || true
echo "multi_machine_test:   $((SECONDS - run_start)) s wall"

# --- the reference: the same world and seed on one machine, the same lockstep timeout ---
cat > "${work}/lockstep_timeout.launch" <<EOF
<launch><param name="/sim/lockstep_timeout_s" value="${lockstep_timeout_s}.0"/></launch>
EOF
echo "multi_machine_test: reference run on one machine (demo.launch) ..."
run_start=${SECONDS}
run_demo reference - - world:=mezzanine leader:=true link:=true "${work}/lockstep_timeout.launch"
echo "multi_machine_test:   $((SECONDS - run_start)) s wall"

status=0
[ "$(build_stamp)" = "${build_at_start}" ] && build_same=true || build_same=false
echo "build_same=${build_same}" >> "${work}/cut.txt"
/usr/bin/python3 - "${work}" "${here}" "${lockstep_timeout_s}" "${cut_s}" <<'PY' || status=$?
import os, re, sys
work, lockstep_timeout_s, cut_s = sys.argv[1], float(sys.argv[3]), float(sys.argv[4])
sys.path.insert(0, sys.argv[2])
from demo_checks import DemoChecks
checks = DemoChecks(work)
check = checks.check
cut = dict(line.split("=", 1) for line in checks.text("cut.txt").splitlines() if "=" in line)
log = checks.text("multi.log")
for robot, address in (("leader", "10.213.77.2"), ("follower", "10.213.77.3")):
    check(re.search(rf"remote\[{address}-\d+\]: ssh connection created", log) is not None,
          f"roslaunch started the {robot}'s part on its host {address} over ssh")
processes = {h: cut.get(f"processes_{h}", "").split() for h in ("base", "leader", "follower")}
print(f"      processes per host: {processes}")
def on(host, node):  # /proc/<pid>/comm: the first 15 characters
    return node[:15] in processes[host]
check(on("follower", "follower_node") and not on("base", "follower_node") and not on("leader", "follower_node") and
      on("leader", "leader_node") and not on("base", "leader_node") and not on("follower", "leader_node") and
      on("base", "sim_node") and on("base", "base_station_node"),
      "each node ran on its own host: sim_node and base_station_node on base, leader_node, follower_node")
if not check(cut.get("reached", "") != "", f"the run reached {cut.get('reached') or '?'} s of sim time: the cut came then"):
    checks.finish()
# The simulator's progress lines carry the wall time and the sim time: while it waits for the
# follower's acknowledgement it prints none. The longest wall gap between two of them must lie
# in the cut, and be most of it.
progress = [(float(w), float(t)) for w, t in re.findall(
    r"\[ INFO\] \[([0-9.]+), ([0-9.]+)\]: \[sim\] t = [0-9.]+ s sim time", log)]
cut_start, cut_end = float(cut.get("cut_start", "nan")), float(cut.get("cut_end", "nan"))
gaps = [(b[0] - a[0], a, b) for a, b in zip(progress, progress[1:])]
gap, last, first = max(gaps) if gaps else (0.0, (0.0, 0.0), (0.0, 0.0))
stalled = min(first[0], cut_end) - max(last[0], cut_start)
check(cut_end - cut_start >= cut_s and stalled >= cut_s - 5,
      f"the cut bit: the link was down {cut_end - cut_start:.1f} s, and the simulator stood still at "
      f"{last[1]:.1f} s of sim time for {gap:.1f} s wall, {stalled:.1f} s of them in the cut: "
      "lockstep waited for the follower")
check(first[0] > cut_end, f"  it went on {first[0] - cut_end:.1f} s after the link was back "
      f"(TCP's retransmission backoff), at {first[1]:.1f} s of sim time")
check(cut.get("build_same") == "true", "the binaries under test did not change during the runs")
for run in ("reference", "multi"):
    check("sent no acknowledgement" not in checks.text(f"{run}.log"),
          f"{run}: no lockstep timeout waited out ({lockstep_timeout_s:.0f} s)")
runs = {run: checks.report(run) for run in ("reference", "multi")}
reference, multi = runs["reference"], runs["multi"]
check(multi["sim_time_s"] == reference["sim_time_s"], f"the run ended at {multi['sim_time_s']} s of sim time, as the reference")
# The robots' own figures and poses, to the bit. Not the base station's localization of them
# (report.json's `localization`, trajectories/<robot>_localization.tum): it localizes a robot in
# the map merged when the first robot's pose of a due frame came in (base_station_node's
# mergeIfDue), which holds the other robot's grids of that frame or not, as their uplinks
# happen to arrive; so it can differ between any two runs, on one machine too. Printed only.
for robot in ("follower", "leader"):
    a, b = reference["robots"][robot], multi["robots"][robot]
    own = lambda figures: {k: v for k, v in figures.items() if k != "localization"}
    check(own(a) == own(b), f"{robot}'s report.json figures the same: ATE x/y/z {b['ate_rmse_m']['x']:.4f}/"
          f"{b['ate_rmse_m']['y']:.4f}/{b['ate_rmse_m']['z']:.4f} m, {b['samples']} poses, levels {b['levels_visited']}")
    lines = checks.lines("reference", robot, "estimate")
    check(checks.lines("multi", robot, "estimate") == lines, f"  all {len(lines) - 1} of its poses the same to the bit")
    la, lb = checks.lines("reference", robot, "localization"), checks.lines("multi", robot, "localization")
    same = sum(x == y for x, y in zip(la, lb))
    print(f"note:   the base station's localization of it: ATE xyz {b['localization']['ate_rmse_m']['xyz']:.4f} m, "
          f"reference {a['localization']['ate_rmse_m']['xyz']:.4f} m; {same} of {len(la)} lines the same "
          f"(not checked: see the comment above)")
# The link: what a robot resent while lockstep stood still (its resend timer runs in wall time)
# came in twice and was discarded once; every queue empty at the end.
for robot in ("follower", "leader"):
    b = multi["link"][robot]
    check(b["queued_at_end"] == 0 and b["duplicates_discarded"] == b["packets_resent"],
          f"{robot}'s link: its queue empty at the end; {b['packets_resent']} packets resent during the "
          f"stall, {b['duplicates_discarded']} duplicates discarded (reference: "
          f"{reference['link'][robot]['packets_resent']} resent)")
check(re.search(r"\[sim\] link of follower: \d+ packets, 0 lost; \d+ acknowledgements, 0 lost", log) and
      re.search(r"\[sim\] link of leader: \d+ packets, 0 lost; \d+ acknowledgements, 0 lost", log),
      "the simulator's relay lost no packet and no acknowledgement")
for name in ("map_25d.ply", "map_25d.pcd"):
    same = open(f"{work}/reference/{name}", "rb").read() == open(f"{work}/multi/{name}", "rb").read()
    check(same, f"the leader's exported {name} the same byte for byte")
levels = sorted(set(reference["robots"]["follower"]["levels_visited"]) | set(reference["robots"]["leader"]["levels_visited"]))
for level in levels:
    same = open(f"{work}/reference/map_level_{level}.pgm", "rb").read() == open(f"{work}/multi/map_level_{level}.pgm", "rb").read()
    check(same, f"merged map level {level} the same cell for cell as the one-machine run's")
check(not os.path.exists(f"{work}/multi/checkpoint_follower") and not os.path.exists(f"{work}/multi/checkpoint_leader"),
      "the finished run's robot checkpoints are removed")
print(f"      wall: reference {reference['wall_time_s']:.0f} s, across three hosts {multi['wall_time_s']:.0f} s")
checks.finish()
PY

echo "multi_machine_test: $([ "${status}" -eq 0 ] && echo PASS || echo FAIL) in $((SECONDS - test_start)) s wall (logs: ${work})"
exit "${status}"
