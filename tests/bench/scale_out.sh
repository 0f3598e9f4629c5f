#!/bin/bash
# scale_out.sh BIN_DIR DEPLOY_DIR [EPISODES STEPS SEED]: episodes per minute of one learner fed
# by one simulated robot, then by two at once on the same DDS domain, told apart by their
# namespaces (rt/sim0/..., rt/sim1/...: nuno train --robots sim0,sim1), each robot with its
# own nuno-hal (fast clock), nuno-perception and nuno-skills. One GA-GAIL iteration of
# EPISODES x STEPS (default 4 x 10) each way, from the same 2 scripted demonstrations; episodes
# per minute = episodes / the iteration's generation_seconds (metrics.csv: resets, pick-and-
# drops, images, the policy). Both robots' services run in both measurements, so that the
# one-robot figure pays for an idle second robot as the two-robot one does. Writes the figures
# on stdout, for docs/benchmarks.md.
set -u
bin=$1
deploy=$2
episodes=${3:-4}
steps=${4:-10}
seed=${5:-1}
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done
  wait 2> /dev/null
  rm -rf "$work"
}
trap cleanup EXIT
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-61} OPENBLAS_NUM_THREADS=1

for robot in sim0 sim1; do
  sed "s/^robot = .*/robot = $robot/" "$deploy/config/hal-sim-fast.conf" > "$work/hal-$robot.conf"
  sed "s/^robot = .*/robot = $robot/" "$deploy/config/perception.conf" > "$work/perception-$robot.conf"
  sed "s/^robot = .*/robot = $robot/" "$deploy/config/skills.conf" > "$work/skills-$robot.conf"
  for service in hal perception skills; do
    "$bin/nuno-$service" --config "$work/$service-$robot.conf" > "$work/$service-$robot.log" 2>&1 &
    pids+=($!)
  done
done
for robot in sim0 sim1; do
  "$bin/nuno" --robot "$robot" robot state --timeout 30 > /dev/null || { echo "FAIL: robot $robot did not come up"; exit 1; }
done
"$bin/nuno" --robot sim0 teach --dataset "$work/demos" --scripted --seed 5 --episodes 2 --max-steps 10 > "$work/teach.log" 2>&1 ||
  { echo "FAIL: nuno teach"; tail "$work/teach.log"; exit 1; }
"$bin/nuno" dataset label "$work/demos" --method last-frames-of-best > /dev/null 2>&1 ||
  "$bin/nuno" dataset label "$work/demos" --episode 0 --frame 1 > /dev/null

measure() {  # measure NAME ROBOTS-ARGS...
  local name=$1
  shift
  /usr/bin/time -f "%e %U %S" -o "$work/$name.time" \
    "$bin/nuno" train --demos "$work/demos" --episodes "$episodes" --steps "$steps" --seed "$seed" --iterations 1 \
    --out "$work/$name" "$@" > "$work/$name.log" 2>&1 || { echo "FAIL: train $name"; tail "$work/$name.log"; exit 1; }
  python3 - "$work/$name/metrics.csv" "$name" "$episodes" "$(cat "$work/$name.time")" << 'EOF'
import csv, sys
row = next(csv.DictReader(open(sys.argv[1])))
generation = float(row["generation_seconds"])
episodes = int(sys.argv[3])
wall, user, system = (float(x) for x in sys.argv[4].split())
print(f"{sys.argv[2]}: {episodes} episodes x {row['environment_steps']} steps in all, generation {generation:.1f} s "
      f"-> {60 * episodes / generation:.2f} episodes/min; iteration {float(row['seconds']):.1f} s; "
      f"nuno train wall {wall:.1f} s, CPU {user + system:.1f} s; aborted episodes {row['aborted_episodes']}")
EOF
}
measure one-robot --robot sim0
measure two-robots --robots sim0,sim1
python3 - "$work/one-robot/metrics.csv" "$work/two-robots/metrics.csv" << 'EOF'
import csv, sys
one, two = (float(next(csv.DictReader(open(f)))["generation_seconds"]) for f in sys.argv[1:3])
print(f"two robots / one robot: {one / two:.2f}x the episodes per minute")
EOF
