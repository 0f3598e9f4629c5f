#!/usr/bin/env bash
# The main job on the simulation, end to end over DDS, as a user would run it by hand:
# start nuno-hal (fast clock), nuno-perception and nuno-skills; record 5 scripted imperfect
# demonstrations with nuno teach; label their goal states; train GA-GAIL with nuno train;
# evaluate the policy with nuno eval; print the success table; leave the learning curve.
#
#   deploy/main-job.sh [BUILD_DIR]        (deploy/bootstrap.sh main builds first, then runs this)
#
# Everything goes into $NUNO_MAIN_OUT (default nuno-main/): demos/, run/ (metrics.csv,
# curve.png, checkpoint, eval/) and the services' logs. Run it again to continue: finished
# steps are kept (demos), training resumes from its checkpoint.
# NUNO_MAIN_ITERATIONS (default 14, the paper's 4,200 samples), ROS_DOMAIN_ID (default 0).
set -euo pipefail

cd "$(dirname "$0")/.."
root=$(pwd)
build=${1:-build}
[[ $build = /* ]] || build="$root/$build"
bin="$build/bin"
out=${NUNO_MAIN_OUT:-nuno-main}
iterations=${NUNO_MAIN_ITERATIONS:-14}
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}
export OPENBLAS_NUM_THREADS=1 QT_QPA_PLATFORM=offscreen
mkdir -p "$out"

# Measured on a 2-core machine (2026-12-16, docs/benchmarks.md, issue 5): teaching
# about 1.5 min, an iteration of 300 samples 3-4 min, the evaluation about 3 min.
minutes=$(( 2 + iterations * 7 / 2 + 3 ))
echo "main job: 5 demonstrations, GA-GAIL for $iterations iterations ($(( iterations * 300 )) samples), 9 evaluation trials;"
echo "          about $minutes minutes on two cores. Output in $out/; Ctrl-C stops, running this again continues."

pids=()
stop_services() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap stop_services EXIT
"$bin/nuno-hal" --config deploy/config/hal-sim-fast.conf > "$out/nuno-hal.log" 2>&1 & pids+=($!)
"$bin/nuno-perception" --config deploy/config/perception.conf > "$out/nuno-perception.log" 2>&1 & pids+=($!)
"$bin/nuno-skills" --config deploy/config/skills.conf > "$out/nuno-skills.log" 2>&1 & pids+=($!)
if ! "$bin/nuno" topic echo rt/nextage/perception/grasp_candidates --once --no-arr --wait 60 --timeout 60 > /dev/null; then
  echo "main job: the services did not start; see $out/nuno-*.log" >&2
  exit 1
fi

step() { echo; echo "== $*"; }
if [ ! -f "$out/demos/dataset.json" ]; then
  step "nuno teach: 5 scripted demonstrations with 30 % random mistakes (the paper's imperfect human)"
  rm -rf "$out/demos.partial"
  "$bin/nuno" teach --dataset "$out/demos.partial" --scripted --error-rate 0.3 --seed 1 --episodes 5 --max-steps 30
  # GA-GAIL's goal discriminator needs at least one goal state: when no episode reached one,
  # record more (at most 5), as a person would.
  for extra in 1 2 3 4 5; do
    "$bin/nuno" dataset label "$out/demos.partial" --method all-goal-states | tee "$out/label.txt"
    grep -q "^all-goal-states: 0 goal labels" "$out/label.txt" || break
    "$bin/nuno" teach --dataset "$out/demos.partial" --resume --scripted --error-rate 0.3 --seed 1 --episodes 1 --max-steps 30
  done
  mv "$out/demos.partial" "$out/demos"
fi
"$bin/nuno" dataset info "$out/demos"

step "nuno train: GA-GAIL, M 10 x T 30, $iterations iterations (status on rt/nuno/learner/status)"
resume=()
[ -f "$out/run/run.txt" ] && resume=(--resume)
"$bin/nuno" train --demos "$out/demos" --method ga-gail --iterations "$iterations" --out "$out/run" "${resume[@]}"

step "nuno eval: 3 trials each from the paper's random reset, flat green-up and crumpled"
"$bin/nuno" eval "$out/run" --init random,flat-green,crumpled --trials 3
echo
echo "learning curve: $out/run/curve.png   metrics: $out/run/metrics.csv   trials: $out/run/eval/"
