#!/usr/bin/env bash
# Installs every Debian package multilevel_mapping builds, tests and runs with. Idempotent and
# quiet when everything is there; works as root or as a user with sudo.
#   scripts/install_deps.sh          what make demo and make test need
#   scripts/install_deps.sh --rviz   also rviz, for demo.launch rviz:=true
#   scripts/install_deps.sh --model  also PyTorch and onnx, for make model (training the ramp detector)
set -euo pipefail

PACKAGES=(
  # build tools
  cmake make g++ ccache
  # ROS 1 from Debian's own packages
  catkin ros-base-dev ros-message-generation ros-message-runtime
  libroscpp-dev librostest-dev python3-rostest python3-roslaunch python3-rospy
  libstd-msgs-dev libstd-srvs-dev libnav-msgs-dev libsensor-msgs-dev libgeometry-msgs-dev
  libros-rosgraph-msgs-dev libtf2-dev libtf2-ros-dev libtf2-msgs-dev
  python3-rosnode python3-rostopic python3-rosbag
  # Python message bindings, so that rostopic echo and rosbag info read our topics
  python3-std-msgs python3-sensor-msgs python3-nav-msgs python3-geometry-msgs python3-tf2-msgs
  python3-rosgraph-msgs
  # std_srvs for the rostest helper that calls the base station's Trigger services
  python3-std-srvs
  # core libraries
  libeigen3-dev libyaml-cpp-dev libembree-dev libnanoflann-dev libcgal-dev libceres-dev liboctomap-dev
  nlohmann-json3-dev zlib1g-dev
  # OpenCV: PNG maps and figures of the base station (core, imgproc, imgcodecs), dnn for the ramp detector
  libopencv-dev
  # PCL: the ICP/GICP baselines in bench/ (a large install: about 370 packages)
  libpcl-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  # the sanitizer and fuzz builds (make sanitize, make fuzz; CI runs both): clang, its
  # sanitizer and libFuzzer runtimes, llvm-symbolizer for readable stack traces
  clang libclang-rt-14-dev llvm
  python3-yaml python3-numpy
  # multi_machine.launch and its test: roslaunch starts remote parts over ssh (paramiko); the
  # test runs an sshd on each host it makes in a network namespace (iproute2: ip netns)
  openssh-client openssh-server python3-paramiko iproute2
)

if [ "${1:-}" = "--rviz" ]; then
  PACKAGES+=(rviz)
fi
if [ "${1:-}" = "--model" ]; then
  PACKAGES+=(python3-torch python3-onnx)
fi

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install_deps: installing ${#missing[@]} Debian packages: ${missing[*]}"
if [ "$(id -u)" -eq 0 ]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1; then
  SUDO=(sudo)
else
  echo "install_deps: not root and no sudo: install these packages by hand: ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
# A fresh machine has no package lists yet; a stale list may name versions no longer served.
"${SUDO[@]}" apt-get update -q >/dev/null
"${SUDO[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done"
