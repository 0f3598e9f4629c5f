#!/bin/bash
# The per-seed columns of results.md's experiment tables, from a `nuno experiment run` out
# folder: final score, mean of the last 15 iterations, best score @ iteration, policy entropy
# and the discriminators' accuracies (D_D demo/generated, D_G goal/generated) at the end;
# from runs with metrics.csv's goal columns also the episodes reaching a goal state, last
# iteration and summed over the last 15.
#   bash docs/results/experiment-table.sh runs/pick-and-place-imperfect-t30
for method in "$1"/*/; do
  printf '%s:' "$(basename "$method")"
  for seed in "$method"seed-*; do
    awk -F, -v seed="$(basename "$seed")" 'NR > 1 { s[NR] = $3; it[NR] = $1; n = NR; e = $15; dd = $5 "/" $6; dg = $7 "/" $8; g[NR] = $20 }
      END { sum = 0; goal = 0; known = 1; for (i = n - 14; i <= n; i++) { sum += s[i]; goal += g[i]; if (g[i] == "") known = 0 }
            best = -1e9; for (i = 2; i <= n; i++) if (s[i] > best) { best = s[i]; at = it[i] }
            printf " %s: %.2f | %.2f | %.2f @ %d | %.2f | %s %s", seed, s[n], sum / 15, best, at, e, dd, dg
            if (known) printf " | goal %d, %d over 15", g[n], goal
            printf ";" }' "$seed/metrics.csv"
  done
  echo
done
