#!/bin/bash
# The folding runs of docs/results.md ("Folding a shirt and a pair of shorts"): the commands
# that ran on 2026-12-23, grouped by kind. Start the fast-clock simulation first, on a
# domain of its own (not one the tests use):
#   mkdir prof && ln -s $PWD/deploy/config/{perception,skills}.conf prof/ &&
#   ln -s $PWD/deploy/config/hal-sim-fast.conf prof/hal.conf && ROS_DOMAIN_ID=57 build/bin/nuno up prof
# then: ROS_DOMAIN_ID=57 bash docs/results/folding-runs.sh RUN_FOLDER
set -u
N=${NUNO:-$(cd "$(dirname "$0")/../.." && pwd)/build/bin/nuno}
export OPENBLAS_NUM_THREADS=1
mkdir -p "$1" && cd "$1"
run() { local name=$1; shift; local t0=$(date +%s); "$N" "$@" > $name.log 2>&1; echo "$name exit $? $(( $(date +%s) - t0 )) s"; }
evalrun() { run $1-eval eval $1 --init straight,turned --trials 5 --seed 1; }

run shirt-perfect teach --task shirt --dataset shirt-perfect --scripted --error-rate 0 --seed 11 --episodes 10  # the ceiling
run shirt-demos teach --task shirt --dataset shirt-demos --scripted --error-rate 0.15 --seed 1 --episodes 5
run shorts-demos teach --task shorts --dataset shorts-demos --scripted --error-rate 0.2 --seed 1 --episodes 5
for seed in 1 2; do
  run shirt-gagail-s$seed train --task shirt --demos shirt-demos --method ga-gail --seed $seed --test-trials 3 --out shirt-gagail-s$seed
  run shorts-gagail-s$seed train --task shorts --demos shorts-demos --method ga-gail --seed $seed --test-trials 3 --out shorts-gagail-s$seed
done
# BC learns from the demonstrations alone: one episode per iteration, for its metrics.
run shirt-bc-s1 train --task shirt --demos shirt-demos --method bc --episodes 1 --seed 1 --test-trials 3 --out shirt-bc-s1
run shorts-bc-s1 train --task shorts --demos shorts-demos --method bc --episodes 1 --seed 1 --test-trials 3 --out shorts-bc-s1
run shirt-gagail-long train --task shirt --demos shirt-demos --method ga-gail --seed 1 --iterations 40 --test-trials 3 --out shirt-gagail-long
# Fewer mistakes: shirt-demos-b folds 3 of 5 (the paper's); shorts-demos-b 0 of 5, so GA-GAIL refuses it (no goal label).
run shirt-demos-b teach --task shirt --dataset shirt-demos-b --scripted --error-rate 0.1 --seed 2 --episodes 5
run shorts-demos-b teach --task shorts --dataset shorts-demos-b --scripted --error-rate 0.1 --seed 2 --episodes 5
run shirt-b-gagail train --task shirt --demos shirt-demos-b --method ga-gail --seed 1 --test-trials 3 --out shirt-b-gagail
run shirt-b-bc train --task shirt --demos shirt-demos-b --method bc --episodes 1 --seed 1 --test-trials 3 --out shirt-b-bc
run shorts-b-gagail train --task shorts --demos shorts-demos-b --method ga-gail --seed 1 --test-trials 3 --out shorts-b-gagail
run shorts-b-bc train --task shorts --demos shorts-demos-b --method bc --episodes 1 --seed 1 --test-trials 3 --out shorts-b-bc
run shirt-b-gagail-long train --task shirt --demos shirt-demos-b --method ga-gail --seed 1 --iterations 40 --test-trials 3 --out shirt-b-gagail-long
for r in shirt-gagail-s1 shirt-gagail-s2 shirt-gagail-long shirt-bc-s1 shorts-gagail-s1 shorts-gagail-s2 shorts-bc-s1 \
         shirt-b-gagail shirt-b-bc shorts-b-bc shirt-b-gagail-long; do
  evalrun $r
done
"$N" explain shirt-b-gagail --image shirt-demos-b/episodes/episode-000000/frame-000.png --out folding-gradcam-shirt-ga-gail.png
"$N" explain shirt-b-bc --image shirt-demos-b/episodes/episode-000000/frame-000.png --out folding-gradcam-shirt-bc.png
"$(dirname "$N")/nuno-learner" plot shirt-gagail-s1 shirt-gagail-s2 shirt-bc-s1 --out folding-shirt.png
"$(dirname "$N")/nuno-learner" plot shorts-gagail-s1 shorts-gagail-s2 shorts-bc-s1 --out folding-shorts.png
