#!/usr/bin/env bash
# Runs the convergence evaluations one after another (issue: physics that converges).
# Each: both planners, 100 tasks per stage (seed 9000), 5 runs per task under start jitter.
# Usage: scripts/convergence_queue.sh NAME[:STAGES] ...   (profiles under docs/results/convergence/)
set -euo pipefail
VW=${VW:-target/release/vw}
D=docs/results/convergence
for spec in "$@"; do
  name=${spec%%:*}; stages=1,2,3,4
  [[ $spec == *:* ]] && stages=${spec#*:}
  out=$D/$name; [[ $stages != 1,2,3,4 ]] && out=$D/$name/stages_${stages//,/}
  mkdir -p "$out"
  echo "$(date -u +%FT%TZ) start $name stages $stages" >> $D/queue.log
  /usr/bin/time -f "%e s wall, %U s user" -o "$out/time.txt" \
    "$VW" eval --approach optimistic,naive --trials 100 --seed 9000 --repeats 5 \
    --stages "$stages" --env-config "$D/$name/env.toml" --out "$out" > "$out/eval.log" 2>&1
  echo "$(date -u +%FT%TZ) done $name: $(cat "$out/time.txt" | head -1)" >> $D/queue.log
done
