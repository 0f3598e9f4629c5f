#!/bin/bash
# The handkerchief's success-against-samples runs of docs/results.md ("Success against
# samples, with test trials"): the two fast-clock scenes `nuno train --scenes 2` needs (a
# nuno-hal, nuno-perception and nuno-skills on each of domains D and D + 1, as
# deploy/main-job.sh starts them), then each method with --test-trials 3, then the scenes
# stopped. Run from the checkout after `deploy/bootstrap.sh build`:
#   bash docs/results/handkerchief-test-trials.sh DEMOS OUT [SEED] [DOMAIN]
# e.g. DEMOS = the main job's nuno-main/demos; METHODS="gail-dqn" runs only those;
# TRAIN_ARGS="--discriminator-input-shift 4" is passed on to nuno train. A run that stopped
# half-way is continued (--resume).
set -u
[ $# -ge 2 ] || { echo "usage: $0 DEMOS OUT [SEED (1)] [DOMAIN (80)]" >&2; exit 2; }
demos=$1 out=$2 seed=${3:-1} domain=${4:-80}
top=$(cd "$(dirname "$0")/../.." && pwd)
bin=${NUNO_BIN:-$top/build/bin}
mkdir -p "$out"
cd "$top"
pids=()
trap 'kill "${pids[@]}" 2>/dev/null; wait' EXIT
for k in 0 1; do
  export ROS_DOMAIN_ID=$(( domain + k ))
  "$bin/nuno-hal" --config deploy/config/hal-sim-fast.conf > "$out/hal-$k.log" 2>&1 & pids+=($!)
  "$bin/nuno-perception" --config deploy/config/perception.conf > "$out/perception-$k.log" 2>&1 & pids+=($!)
  "$bin/nuno-skills" --config deploy/config/skills.conf > "$out/skills-$k.log" 2>&1 & pids+=($!)
done
for k in 0 1; do
  ROS_DOMAIN_ID=$(( domain + k )) "$bin/nuno" topic echo rt/nextage/perception/grasp_candidates --once > /dev/null \
    || { echo "scene $k (domain $(( domain + k ))) did not start: see $out/*-$k.log" >&2; exit 1; }
done
export ROS_DOMAIN_ID=$domain
for m in ${METHODS:-ga-gail gail-edpn ga-gail-dqn gail-dqn}; do
  run="$out/$m-$seed"
  echo "$m seed $seed: $(date +%T)"
  "$bin/nuno" train --demos "$demos" --method "$m" --scenes 2 --test-trials 3 --seed "$seed" --out "$run" \
    ${TRAIN_ARGS:-} $([ -d "$run" ] && echo --resume) > "$run.log" 2>&1
  echo "$m seed $seed: exit $? $(date +%T); $run/curve.png, $run/test.csv"
done
