#!/bin/bash
# How rung 1o's start was found (issue 30; docs/lab/walking_rungs.md, Session 28, "A slower gait by
# random samples"): rounds of speed_scan.py at the command 0.45 m/s (rung1n_quiet.toml), each from the
# last round's slowest whole 30 s walker, starting from rung 1m's validated best at 90 generations
# (rung1n_start.toml, a copy of it: the run folder's validation/ has moved on since).
# Prints each round's summary and leaves the rounds' controllers in OUT (default: a new temporary
# folder); about 2 minutes a round on two free cores.
#
#   experiments/lab/walking/rungs/rung1o_seed.sh [OUT]
set -euo pipefail
D=$(cd "$(dirname "$0")" && pwd)
R=$D/../../../..
OUT=${1:-$(mktemp -d)}
mkdir -p "$OUT"
scan() {
  /usr/bin/python3 "$D/../analysis/speed_scan.py" "$1" --config "$D/rung1n.toml" --scenario "$D/rung1n_quiet.toml" \
    --samples 200 --duration 30 --keep 1 --neurowalk "$R/build/neurowalk" --radius "$2" --seed "$3" --out "$OUT/round$3" \
    > "$OUT/round$3.jsonl"
}
prev=$D/rung1n_start.toml
for round in 2 3 4 5 6; do
  radius=0.08; [ $round -eq 2 ] && radius=0.12
  scan "$prev" $radius $round
  prev=$(ls "$OUT"/round${round}_rank0_*.toml)
done
echo "rounds in $OUT"
