#!/bin/bash
# dead_peers.sh BIN_DIR DEPLOY_DIR [COUNT]: processes that die without saying goodbye (kill -9) must
# not make nuno-hal undiscoverable. 150 `nuno topic echo` of joint_states are started one after
# the other (COUNT, default 50) and killed with SIGKILL while they receive; then a new `nuno robot state` must
# still find nuno-hal. With Fast DDS 2.9.1's shared-memory transport it did not (150: 3 runs of
# 3; 50: 1 of 1; a listener looping on a dead writer's message: why nuno's profile is UDP only,
# deploy/dds/nuno_qos.xml). Runs in about 30 s.
set -u
bin=$1
deploy=$2
count=${3:-50}
export ROS_DOMAIN_ID=$(( (${NUNO_TEST_DOMAIN_BASE:-150} + 21) % 233 ))
work=$(mktemp -d)
hal_pid=
cleanup() {
  [ -n "$hal_pid" ] && kill "$hal_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
printf '[hal]\ndriver = sim\ncamera_rate_hz = 10\nrealtime_priority = 0\nurdf = %s/urdf/nextage.urdf\n[sim]\nclock = fast\n' \
  "$deploy" > "$work/hal.conf"
"$bin/nuno-hal" --config "$work/hal.conf" > "$work/hal.log" 2>&1 &
hal_pid=$!
for _ in $(seq 1 30); do "$bin/nuno" robot state > /dev/null 2>&1 && break; sleep 1; done
"$bin/nuno" robot state > /dev/null 2>&1 || { echo "FAIL: nuno-hal not found at the start"; cat "$work/hal.log"; exit 1; }

pids=()
for _ in $(seq 1 "$count"); do
  "$bin/nuno" topic echo rt/nextage/joint_states --no-arr --wait 5 > /dev/null 2>&1 &
  pids+=($!)
  sleep 0.15
done
sleep 1.5
{ kill -9 "${pids[@]}"; wait "${pids[@]}"; } 2>/dev/null  # the shell's "Killed" lines too
sleep 1

if ! "$bin/nuno" robot state --timeout 10 > "$work/state.txt" 2>&1; then
  echo "FAIL: after $count processes killed by SIGKILL, a new one does not find nuno-hal:"
  cat "$work/state.txt"
  exit 1
fi
kill "$hal_pid"
wait "$hal_pid"
status=$?
hal_pid=
[ "$status" -eq 0 ] || { echo "FAIL: nuno-hal exited $status"; cat "$work/hal.log"; exit 1; }
echo "dead_peers: nuno-hal found after $count peers killed by SIGKILL"
