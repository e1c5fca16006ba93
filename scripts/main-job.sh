#!/usr/bin/env bash
# The README's main job (`make run`): a standing episode with its pictures, a short walk with its 3D
# replay page, the small smoke campaign
# (PD stance) and a small walking campaign on the reference controller, with their tables. Outputs
# go to results/runs/main/.
set -euo pipefail
NW=${1:-build/neurowalk}
OUT=results/runs/main
mkdir -p "$OUT"
echo "== stance episode (PD stand controller, 10 s, seed 1, torque noise on)"
"$NW" walk --controller stand --duration 10 --seed 1 --record "$OUT/stand.csv" --json | tee "$OUT/stand.json"
echo "== plots of the recording"
"$NW" plot "$OUT/stand.csv" --out "$OUT/plots"
"$NW" metrics "$OUT/stand.csv" --json > "$OUT/stand_metrics.json"
echo "== a short recorded walk (reference controller, 0.9 m/s, 5 s at 1 kHz) and its 3D replay (docs/replay.md)"
"$NW" walk --controller results/reference/straight.toml --v-ref 0.9 --duration 5 --seed 1 --record "$OUT/walk.csv" \
  --record-rate 1000 --json > "$OUT/walk.json"
"$NW" replay "$OUT/walk.csv" --out "$OUT/plots/replay.html"
if "$NW" campaign --help >/dev/null 2>&1 && [ -f experiments/smoke.toml ]; then
  echo "== smoke campaign (experiments/smoke.toml)"
  rm -rf "$OUT/smoke"
  "$NW" campaign run experiments/smoke.toml --out "$OUT/smoke"
  "$NW" campaign export "$OUT/smoke"
  echo "-- $OUT/smoke/final.csv"
  cat "$OUT/smoke/final.csv"
fi
if [ -f experiments/main_walk.toml ]; then
  echo "== walking campaign on the reference controller (experiments/main_walk.toml, released)"
  rm -rf "$OUT/walk"
  "$NW" campaign run experiments/main_walk.toml --out "$OUT/walk"
  "$NW" campaign export "$OUT/walk"
  echo "-- $OUT/walk/final.csv"
  cat "$OUT/walk/final.csv"
fi
echo "== done: $OUT"
