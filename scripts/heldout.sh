#!/usr/bin/env bash
# Held-out walking measurement (docs/walking.md): CONTROLLER at lateral-assist SCALE (0 = released)
# on seeds FIRST..LAST (default 101..110), DURATION s (default 20), v_ref VREF (default 0.65), walking
# start with START_LAT m/s lateral speed (default 0.3). One JSON line per seed on stdout, then a
# summary line {"summary": ...}.
#   scripts/heldout.sh CONTROLLER SCALE [FIRST LAST DURATION VREF START_LAT]
# NW_SET="NAME=VALUE ..." overrides controller parameters (walk --set), NW_FLAGS adds walk flags
# (e.g. "--leg-collisions physical"), NW_BIN the binary.
set -euo pipefail
C=$1; S=$2; FIRST=${3:-101}; LAST=${4:-110}; D=${5:-20}; V=${6:-0.65}; LAT=${7:-0.3}
BIN=${NW_BIN:-build/neurowalk}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
assist=true; python3 -c "import sys; sys.exit(0 if float('$S') > 0 else 1)" || assist=false
cat > "$tmp/sc.toml" <<TOML
name = "heldout_$S"
v_ref = $V
h_ref = 0.0

[options]
duration_s = $D
torque_noise = true
start_state = "walking"
start_lateral_mps = $LAT
lateral_assist = $assist
lateral_assist_scale = $( $assist && echo "$S" || echo 1.0 )
stop_at_fall = true
TOML
flag=""; $assist && flag="--lateral-assist"
for kv in ${NW_SET:-}; do flag="$flag --set $kv"; done
flag="$flag ${NW_FLAGS:-}"
for N in $(seq "$FIRST" "$LAST"); do
  "$BIN" walk --controller "$C" --scenario "$tmp/sc.toml" $flag --duration "$D" --seed "$N" --json > "$tmp/one.json" 2>/dev/null || true
  python3 -c "import json,sys; d=json.load(open('$tmp/one.json')); d['seed']=$N; print(json.dumps(d))"
done | tee "$tmp/all.jsonl"
python3 - "$tmp/all.jsonl" "$D" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
D = float(sys.argv[2])
ts = [r.get("time_s", 0.0) for r in rows]
coll = [r.get("leg_collisions", 0) for r in rows]
walked = sum(1 for r in rows if not r.get("fell"))
sp = [r.get("mean_speed_mps") for r in rows if r.get("mean_speed_mps") is not None]
print(json.dumps({"summary": {"seeds": len(rows), "walked": walked, "mean_time_s": sum(ts) / max(1, len(ts)),
                              "min_time_s": min(ts) if ts else None, "mean_speed_mps": sum(sp) / max(1, len(sp)) if sp else None,
                              "mean_leg_collisions": sum(coll) / max(1, len(coll))}}))
PY
