#!/usr/bin/env bash
# Issue 5 acceptance measurement (docs/walking.md): CONTROLLER walked released, torque noise on,
# at v_ref in {0.40 .. 0.90} on seeds 1..SEEDS for DURATION s with the controller's own start
# (`walk --start auto`), plus the 0.4 <-> 0.9 m/s speed-switch profile on the same seeds.
# Per episode one JSON line (fell, time, speed after 5 s, heading change, leg collisions, stride
# length and period, swing ratio, torso pitch, metabolic cost of transport); then one summary line
# per speed and a Markdown table. Runs two episodes at a time. NW_WALK_FLAGS adds walk flags to every
# episode: the held-out physics of issue 30's acceptance, e.g.
#   NW_WALK_FLAGS="--solver quickstep --iterations 100" scripts/acceptance.sh C 10 60 "0.40 0.65 0.90"
#   NW_WALK_FLAGS="--foot-friction 0.7" scripts/acceptance.sh C 10 60 "0.40 0.65 0.90"
#   scripts/acceptance.sh CONTROLLER [SEEDS] [DURATION] [SPEEDS]
set -euo pipefail
C=$1; N=${2:-10}; D=${3:-60}; SPEEDS=${4:-"0.40 0.50 0.60 0.65 0.70 0.80 0.90"}
BIN=${NW_BIN:-build/neurowalk}
read -r -a EXTRA <<< "${NW_WALK_FLAGS:-}"
ROOT=$(cd "$(dirname "$0")/.." && pwd)
MASS=$("$BIN" model info --json | python3 -c "import json,sys; print(json.load(sys.stdin)['mass_kg'])")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
one() {  # v seed -> one JSON line in $tmp/v_seed.json
  local v=$1 s=$2 tag=$1_$2 args
  if [ "$v" = switch ]; then args="--scenario $ROOT/experiments/scenarios/speed_switch.toml"; else args="--v-ref $v --h-ref 0"; fi
  "$BIN" walk --controller "$C" $args "${EXTRA[@]}" --duration "$D" --seed "$s" --record "$tmp/$tag.csv" --record-rate 100 --json > "$tmp/$tag.walk.json" 2>/dev/null || true
  "$BIN" metrics "$tmp/$tag.csv" --from 5 --json > "$tmp/$tag.metrics.json" 2>/dev/null || echo '{}' > "$tmp/$tag.metrics.json"
  python3 - "$tmp/$tag" "$v" "$s" "$MASS" <<'PY' > "$tmp/$tag.json"
import csv, json, sys
base, v, s, mass = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
w = json.load(open(base + ".walk.json")); m = json.load(open(base + ".metrics.json"))
rows = list(csv.DictReader(open(base + ".csv")))
e5 = x5 = None
for r in rows:
    if float(r["t_s"]) >= 5.0:
        e5, x5 = float(r["c_energy_J"]), float(r["com_x_m"]); break
cot = None
if e5 is not None and rows:
    e1, x1 = float(rows[-1]["c_energy_J"]), float(rows[-1]["com_x_m"])
    if x1 - x5 > 0.1: cot = (e1 - e5) / (mass * 9.81 * (x1 - x5))  # metabolic cost of transport
out = {"v_ref": v, "seed": s, "fell": w.get("fell"), "time_s": w.get("time_s"),
       "speed_after_5s": m.get("mean_speed_mps"), "heading_change_rad": w.get("heading_change_rad"),
       "leg_collisions": w.get("leg_collisions"), "stride_length_m": m.get("stride_length_m"),
       "stride_period_s": m.get("stride_period_s"),
       "swing_ratio": (lambda xs: sum(xs) / len(xs) if xs else None)([l["swing_ratio"] for l in m.get("legs", []) if l.get("swing_ratio") is not None]),
       "torso_pitch_rad": w.get("mean_torso_pitch_rad"), "cot": cot}
print(json.dumps(out))
PY
  rm -f "$tmp/$tag.csv"
}
jobs_=()
for v in $SPEEDS switch; do for s in $(seq 1 "$N"); do
  one "$v" "$s" & jobs_+=($!)
  if [ ${#jobs_[@]} -ge 2 ]; then wait "${jobs_[0]}"; jobs_=("${jobs_[@]:1}"); fi
done; done
wait
for v in $SPEEDS switch; do for s in $(seq 1 "$N"); do cat "$tmp/${v}_$s.json"; done; done | tee "$tmp/all.jsonl"
python3 "$ROOT/scripts/acceptance_table.py" "$tmp/all.jsonl" "$D"
