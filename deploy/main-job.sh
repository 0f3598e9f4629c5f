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
# NUNO_MAIN_ITERATIONS (default 14, the paper's 4,200 samples), ROS_DOMAIN_ID (default 0),
# NUNO_MAIN_SCENES (default 2: two simulated robots, on domains ROS_DOMAIN_ID and the next,
# train runs an episode on each at once; teach and eval use the first).
set -euo pipefail

cd "$(dirname "$0")/.."
root=$(pwd)
build=${1:-build}
[[ $build = /* ]] || build="$root/$build"
bin="$build/bin"
out=${NUNO_MAIN_OUT:-nuno-main}
iterations=${NUNO_MAIN_ITERATIONS:-14}
scenes=${NUNO_MAIN_SCENES:-2}
[[ $scenes =~ ^[1-9][0-9]*$ ]] || { echo "main job: NUNO_MAIN_SCENES=$scenes: give a number of scenes, 1 or more (default 2)" >&2; exit 2; }
domain=${ROS_DOMAIN_ID:-0}
export ROS_DOMAIN_ID=$domain
export OPENBLAS_NUM_THREADS=1 QT_QPA_PLATFORM=offscreen
mkdir -p "$out"

# Measured on a 2-core machine (docs/benchmarks.md, issue 5): teaching about 1 min, an
# iteration of 300 samples about 2 min on one scene and 51-70 s on two (2026-12-23), the
# evaluation 2-4 min.
per_iteration_s=$(( scenes > 1 ? 65 : 130 ))
minutes=$(( 2 + iterations * per_iteration_s / 60 + 3 ))
echo "main job: 5 demonstrations, GA-GAIL for $iterations iterations ($(( iterations * 300 )) samples), 9 evaluation trials,"
echo "          $scenes simulated scenes: about $minutes minutes on two cores. Output in $out/; Ctrl-C stops, running this again continues."

pids=()
stop_services() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap stop_services EXIT
# A robot per scene, its services on its own domain; logs nuno-NAME.log (scene 1), nuno-NAME-2.log, ...
log_of() { if (( $2 == 0 )); then echo "$out/nuno-$1.log"; else echo "$out/nuno-$1-$(( $2 + 1 )).log"; fi; }
for (( k = 0; k < scenes; k++ )); do
  export ROS_DOMAIN_ID=$(( domain + k ))
  "$bin/nuno-hal" --config deploy/config/hal-sim-fast.conf > "$(log_of hal $k)" 2>&1 & pids+=($!)
  "$bin/nuno-perception" --config deploy/config/perception.conf > "$(log_of perception $k)" 2>&1 & pids+=($!)
  "$bin/nuno-skills" --config deploy/config/skills.conf > "$(log_of skills $k)" 2>&1 & pids+=($!)
done
export ROS_DOMAIN_ID=$domain
for (( k = 0; k < scenes; k++ )); do
  if ! ROS_DOMAIN_ID=$(( domain + k )) "$bin/nuno" topic echo rt/nextage/perception/grasp_candidates --once \
       --no-arr --wait 60 --timeout 60 > /dev/null; then
    echo "main job: the services of scene $(( k + 1 )) (domain $(( domain + k ))) did not start; see $(log_of hal $k) and the others" >&2
    exit 1
  fi
done

step() { echo; echo "== $*"; }
if [ ! -f "$out/demos/dataset.json" ]; then
  step "nuno teach: 5 scripted demonstrations with 30 % random mistakes (the paper's imperfect human)"
  rm -rf "$out/demos.partial"
  "$bin/nuno" teach --dataset "$out/demos.partial" --scripted --error-rate 0.3 --seed 1 --episodes 5 --max-steps 30
  # GA-GAIL's goal discriminator needs at least one goal state: when no episode reached one,
  # record more (at most 5), as a person would.
  for _ in 1 2 3 4 5; do
    "$bin/nuno" dataset label "$out/demos.partial" --method all-goal-states | tee "$out/label.txt"
    grep -q "^all-goal-states: 0 goal labels" "$out/label.txt" || break
    "$bin/nuno" teach --dataset "$out/demos.partial" --resume --scripted --error-rate 0.3 --seed 1 --episodes 1 --max-steps 30
  done
  mv "$out/demos.partial" "$out/demos"
fi
"$bin/nuno" dataset info "$out/demos"

step "nuno train: GA-GAIL, M 10 x T 30, $iterations iterations on $scenes scenes (status on rt/nuno/learner/status)"
resume=()
[ -f "$out/run/run.txt" ] && resume=(--resume)
"$bin/nuno" train --demos "$out/demos" --method ga-gail --iterations "$iterations" --scenes "$scenes" --out "$out/run" \
  "${resume[@]}"

step "nuno eval: 3 trials each from the paper's random reset, flat green-up and crumpled"
"$bin/nuno" eval "$out/run" --init random,flat-green,crumpled --trials 3
echo
echo "learning curve: $out/run/curve.png   metrics: $out/run/metrics.csv   trials: $out/run/eval/"
