#!/bin/bash
# Copies an experiment's per-seed metrics.csv files into docs/results/metrics/NAME/ in the
# run folder's layout (METHOD/seed-N/metrics.csv), so that the figures results.md gives can
# be recomputed once the run folder is gone, e.g. with experiment-table.sh:
#   bash docs/results/keep-metrics.sh runs/pick-and-place-imperfect-160-seeds-4-5
#   bash docs/results/experiment-table.sh docs/results/metrics/pick-and-place-imperfect-160-seeds-4-5
set -euo pipefail
out=${1:?usage: keep-metrics.sh OUT [NAME] (OUT: an experiment out folder; NAME: its basename by default)}
name=${2:-$(basename "$out")}
kept="$(dirname "$0")/metrics/$name"
found=0
for csv in "$out"/*/seed-*/metrics.csv; do
  [ -e "$csv" ] || continue
  run=${csv#"$out"/}
  mkdir -p "$kept/$(dirname "$run")"
  cp "$csv" "$kept/$run"
  found=$((found + 1))
done
[ "$found" -gt 0 ] || { echo "keep-metrics.sh: no METHOD/seed-N/metrics.csv under $out (fix: give an experiment's out folder)" >&2; exit 1; }
echo "kept $found metrics.csv files in $kept"
