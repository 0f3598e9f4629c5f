#!/bin/bash
# two_hosts.sh BIN_DIR DEPLOY_DIR: nuno across two hosts, made on this machine as network
# namespaces, UDP only (no shared memory between the hosts): nuno-hal on host a;
# nuno-perception, nuno-skills and the learner's commands on host b. First a direct link
# (10.77.0.1 - 10.77.0.2, one subnet), then instead a router r between two subnets (a at
# 10.77.1.2, b at 10.77.2.2), which forwards unicast and, like any router without a multicast
# routing daemon, no multicast. Three networks:
#   multicast        the direct link: discovery as DDS does by default; nuno teach, nuno train
#   no multicast     the router: nothing is found, then ROS_STATIC_PEERS works
#   discovery server the same, with a Fast DDS discovery server on a (ROS_DISCOVERY_SERVER)
# Needs root for `ip netns` (CI runs as root); exits 77 (skipped) without. docs/interop.md.
set -u
bin=$1
deploy=$2
if [ "$(id -u)" != 0 ] || ! command -v ip > /dev/null; then
  echo "SKIP: needs root and iproute2 (ip netns)"
  exit 77
fi

a=nuno-a-$$ b=nuno-b-$$ r=nuno-r-$$
work=$(mktemp -d)
pids=()
failed=0
stop_all() {  # SIGTERM, then SIGKILL for what is still there after 10 s
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done
  for _ in $(seq 100); do
    local alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2> /dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -9 "$p" 2> /dev/null; done
  wait 2> /dev/null
  pids=()
}
cleanup() {
  stop_all
  for ns in "$a" "$b" "$r"; do ip netns del "$ns" 2> /dev/null; done
  rm -rf "$work"
}
trap cleanup EXIT

link() {  # link NS1 IF1 ADDR1 NS2 IF2 ADDR2: a veth pair between two namespaces
  ip link add "$2" type veth peer name "$5" && ip link set "$2" netns "$1" && ip link set "$5" netns "$4" &&
    ip -n "$1" addr add "$3" dev "$2" && ip -n "$4" addr add "$6" dev "$5" &&
    ip -n "$1" link set "$2" up && ip -n "$4" link set "$5" up
}
ip netns add "$a" && ip netns add "$b" && ip netns add "$r" || { echo "FAIL: ip netns add"; exit 1; }
for ns in "$a" "$b" "$r"; do ip -n "$ns" link set lo up; done
link "$a" da$$ 10.77.0.1/24 "$b" db$$ 10.77.0.2/24 || { echo "FAIL: the direct link"; exit 1; }
# A multicast send needs a route.
ip -n "$a" route add 224.0.0.0/4 dev da$$
ip -n "$b" route add 224.0.0.0/4 dev db$$

# nuno's QoS profile is UDP only (deploy/dds/nuno_qos.xml), so the two namespaces talk over
# their network, not over the /dev/shm they share.
export ROS_DOMAIN_ID=7
export OPENBLAS_NUM_THREADS=1 QT_QPA_PLATFORM=offscreen

on() {  # on NS COMMAND...: run in a namespace with the phase's environment
  local ns=$1
  shift
  ip netns exec "$ns" env "${phase_env[@]}" "$@"
}
start() {  # start NS NAME COMMAND...: in the background; ip and env exec, so $! is the program
  local ns=$1 name=$2
  shift 2
  ip netns exec "$ns" env "${phase_env[@]}" "$@" > "$work/$phase-$name.log" 2>&1 &
  pids+=($!)
}
check() {  # check WHAT COMMAND...: on host b; passes when it exits 0
  local what=$1
  shift
  local started=$SECONDS
  if on "$b" "$@" > "$work/out" 2>&1; then
    echo "ok: $phase: $what ($((SECONDS - started)) s)"
  else
    echo "FAIL: $phase: $what (exit $?):"
    tail -n 15 "$work/out"
    for log in "$work/$phase"-*.log; do echo "--- $(basename "$log"):"; tail -n 8 "$log"; done
    failed=1
  fi
}
stack() {  # the services: the HAL on a, perception and skills on b
  start "$a" hal "$bin/nuno-hal" --config "$deploy/config/hal-sim-fast.conf"
  start "$b" perception "$bin/nuno-perception" --config "$deploy/config/perception.conf"
  start "$b" skills "$bin/nuno-skills" --config "$deploy/config/skills.conf"
}
crossing() {  # what must work from b with the HAL on a
  check "nuno robot state reaches nuno-hal on the other host" "$bin/nuno" robot state --timeout 20
  check "nuno teach records an episode through perception, skills and the HAL" \
    "$bin/nuno" teach --dataset "$work/$phase-demos" --scripted --seed 5 --episodes 1 --max-steps 2
}

phase=multicast phase_env=(PHASE=multicast)
stack
crossing
check "nuno dataset label" "$bin/nuno" dataset label "$work/$phase-demos" --episode 0 --frame 1
check "nuno train: one GA-GAIL iteration on b with the robot on a" \
  "$bin/nuno" train --demos "$work/$phase-demos" --episodes 1 --steps 2 --iterations 1 --threads 1 \
  --out "$work/$phase-run"
stop_all

# The direct link down, the router up: unicast crosses, multicast does not. (One path at a
# time: with both, Fast DDS 2.9 once aborted nuno-hal on an assertion in
# PDP::check_remote_participant_liveliness, a participant discovered twice; docs/interop.md.)
ip -n "$a" link set da$$ down
link "$a" ra$$ 10.77.1.2/24 "$r" ar$$ 10.77.1.1/24 || { echo "FAIL: a's link to the router"; exit 1; }
link "$b" rb$$ 10.77.2.2/24 "$r" br$$ 10.77.2.1/24 || { echo "FAIL: b's link to the router"; exit 1; }
ip netns exec "$r" sysctl -qw net.ipv4.ip_forward=1
ip -n "$a" route add 10.77.2.0/24 via 10.77.1.1
ip -n "$b" route add 10.77.1.0/24 via 10.77.2.1
phase=no-multicast phase_env=(PHASE=no-multicast)
stack
sleep 2
if on "$b" "$bin/nuno" robot state --timeout 5 > "$work/out" 2>&1; then
  echo "FAIL: $phase: nuno-hal was found without multicast and without peers; the test proves nothing"
  failed=1
else
  echo "ok: $phase: without peers nothing is found across (as expected)"
fi
stop_all
phase=static-peers phase_env=("ROS_STATIC_PEERS=10.77.1.2;10.77.2.2")
stack
crossing
stop_all

phase=discovery-server phase_env=(ROS_DISCOVERY_SERVER=10.77.1.2:11811)
start "$a" server fast-discovery-server -i 0 -l 10.77.1.2 -p 11811
sleep 1
stack
crossing
stop_all

[ $failed = 0 ] && echo "two hosts: all passed"
exit $failed
