#!/usr/bin/env bash
# Runs campaign stages one after another (docs/walking.md, Session 5): each stage starts from the
# previous stage's exported best (its config names it as base). A stage is stopped early, and
# exported, once its best cost has stayed at or below TARGET for the last 5 iterations (after at
# least MIN iterations); otherwise it runs to its configured iterations. The chain stops after a
# stage whose best cost is above NW_STOP_ABOVE (default 400): its best does not walk, so the next
# stage would start from nothing. One line per stage in LOG.
#   scripts/curriculum.sh TARGET MIN LOG NAME:CONFIG [NAME:CONFIG ...]    (runs go to results/runs/dof10/NAME)
set -euo pipefail
TARGET=$1; MIN=$2; LOG=$3; shift 3
BIN=${NW_BIN:-build/neurowalk}
for st in "$@"; do
  n=${st%%:*}; cfg=${st#*:}; dir=results/runs/dof10/$n
  echo "$(date +%T) start $n ($cfg)" >> "$LOG"
  "$BIN" campaign run "$cfg" --out "$dir" --threads 2 --no-progress > "/tmp/curriculum_$n.log" 2>&1 &
  pid=$!
  while kill -0 $pid 2> /dev/null; do
    sleep 10
    if python3 - "$dir/log.jsonl" "$TARGET" "$MIN" <<'PY'
import json, sys
try:
    rows = [json.loads(l) for l in open(sys.argv[1])]
except (OSError, ValueError):
    sys.exit(1)
target, least = float(sys.argv[2]), int(sys.argv[3])
ok = len(rows) >= max(least, 5) and all(r["best_cost"] <= target for r in rows[-5:])
sys.exit(0 if ok else 1)
PY
    then
      kill $pid; wait $pid || true
      "$BIN" campaign export "$dir" 2>> "/tmp/curriculum_$n.log"
      break
    fi
  done
  wait $pid 2> /dev/null || true
  [ -f "$dir/best/job_0.toml" ] || { echo "$(date +%T) $n: no best controller; stopping" >> "$LOG"; exit 1; }
  echo "$(date +%T) done $n: $(python3 -c "import csv; r=list(csv.DictReader(open('$dir/final.csv')))[0]; print('iterations', r['iterations'], 'best_cost', r['best_cost'], 'best_time_s', r['best_time_s'], 'speed', r['best_mean_speed_mps'])")" >> "$LOG"
  python3 -c "import csv,sys; r=list(csv.DictReader(open('$dir/final.csv')))[0]; sys.exit(0 if float(r['best_cost']) <= float('${NW_STOP_ABOVE:-400}') else 1)" ||
    { echo "$(date +%T) $n: best cost above ${NW_STOP_ABOVE:-400}; stopping the chain" >> "$LOG"; exit 1; }
done
