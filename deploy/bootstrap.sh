#!/usr/bin/env bash
# Set up nuno on a Debian 12 machine and run it:
#   deploy/bootstrap.sh main   install what is missing, build, run the main job on the simulation
#                              (deploy/main-job.sh: teach, train GA-GAIL, evaluate; about 20 min)
#   deploy/bootstrap.sh demo   install what is missing, build, run `nuno demo` on the simulation
#   deploy/bootstrap.sh test   install what is missing, build, run every test (what CI runs)
#   deploy/bootstrap.sh build  install what is missing and build
# Idempotent: a second run installs nothing and rebuilds only what changed.
set -euo pipefail

cd "$(dirname "$0")/.."
build_dir=${NUNO_BUILD_DIR:-build}
jobs=${NUNO_JOBS:-2}

if [ "${1:-build}" = test ]; then
  # The ROS 1 driver's tests start a rosmaster here, and ROS 1 nodes tell each other their
  # host's name (unless ROS_HOSTNAME or ROS_IP says otherwise): without these names (a
  # container or chroot with no /etc/hosts) those tests only time out, one by one.
  hosts=(localhost)
  if [ -z "${ROS_HOSTNAME:-}${ROS_IP:-}" ]; then hosts+=("$(uname -n)"); fi
  for host in "${hosts[@]}"; do
    getent hosts "$host" > /dev/null || {
      echo "bootstrap: the host name '$host' does not resolve; the ROS 1 driver's tests need it" \
           "(fix: add '127.0.0.1 localhost' and '127.0.1.1 $(uname -n)' to /etc/hosts)" >&2
      exit 1
    }
  done
fi

# Debian 12 packages nuno builds and runs with (docs/architecture.md, "Dependencies").
packages=(
  build-essential cmake pkg-config git
  libfastrtps-dev libfastcdr-dev fastddsgen
  libeigen3-dev libopencv-dev libsimbody-dev liburdfdom-dev liburdfdom-headers-dev libtinyxml2-dev
  liborocos-kdl-dev libkdl-parser-dev
  libtorch-dev libopenblas0-pthread
  # Debian's PyTorch for the learner bench's comparison and the checkpoint readers in
  # docs/results/ (run with /usr/bin/python3; 169 MB beside libtorch).
  python3-torch
  libcli11-dev libspdlog-dev nlohmann-json3-dev libsystemd-dev systemd
  libgtest-dev libgmock-dev libbenchmark-dev
  cyclonedds-dev cyclonedds-tools fastdds-tools iproute2
  clang libclang-rt-14-dev
  # ROS 1, for the real robot's driver (nextage-ros1) and its emulator; control_msgs is
  # generated from its definition by genaction and gencpp (hal/drivers/nextage_ros1).
  libroscpp-dev libactionlib-dev libactionlib-msgs-dev libsensor-msgs-dev libtrajectory-msgs-dev
  libstd-msgs-dev libstd-srvs-dev python3-genmsg python3-gencpp python3-rosmaster
  ros-actionlib-msgs ros-std-msgs ros-trajectory-msgs ros-geometry-msgs ros-sensor-msgs
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "bootstrap: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi

cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$build_dir.configure.log" 2>&1 \
  || { cat "$build_dir.configure.log"; exit 1; }
echo "bootstrap: building in $build_dir with $jobs jobs (the first build takes several minutes)"
cmake --build "$build_dir" -j"$jobs"

case "${1:-build}" in
  build) ;;
  main)
    shift
    exec deploy/main-job.sh "$build_dir" "$@"
    ;;
  demo)
    shift
    exec "$build_dir/bin/nuno" demo "$@"
    ;;
  test)
    shift
    # A private DDS domain per run keeps tests away from any stack running on this machine.
    export NUNO_TEST_DOMAIN_BASE=${NUNO_TEST_DOMAIN_BASE:-$((100 + RANDOM % 100))}
    exec ctest --test-dir "$build_dir" --output-on-failure -j"$jobs" "$@"
    ;;
  *)
    echo "usage: $0 main|demo|test|build" >&2
    exit 2
    ;;
esac
