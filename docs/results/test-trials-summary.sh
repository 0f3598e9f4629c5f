#!/bin/bash
# The figures results.md quotes for `nuno train --test-trials` runs: per-iteration test
# successes, their total, aborted trials, trials that reached the goal at some step, the first
# and last five iterations, and training episodes aborted.
#   bash docs/results/test-trials-summary.sh RUN...
for run in "$@"; do
  awk -F, -v run="$run" 'NR > 1 { s[$1] += $7; n++; aborted += $5; if ($8 > 0) reached++; total += $7; if ($1 > last) last = $1 }
    END { line = ""; for (i = 1; i <= last; i++) line = line " " s[i]
          first5 = 0; last5 = 0; for (i = 1; i <= 5; i++) first5 += s[i]; for (i = last - 4; i <= last; i++) last5 += s[i]
          printf "%s:%s = %d/%d, aborted %d, reached %d, first five %d, last five %d\n", run, line, total, n, aborted, reached, first5, last5 }' "$run/test.csv"
  awk -F, 'NR > 1 { aborted += $21; n += $3 } END { printf "  training episodes aborted %d of %d\n", aborted, n }' "$run/metrics.csv"
done
