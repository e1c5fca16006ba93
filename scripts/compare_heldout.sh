#!/usr/bin/env bash
# Compare controllers on the same raw seeds (released, 20 s, v_ref 0.65, walking start with 0.3 m/s
# lateral speed: experiments/lab/walking/heldout/released_20s.toml): one `neurowalk probe` per
# controller on P threads, then one line per controller sorted by mean time walked. Used to choose
# among validated candidates of several campaigns on a common seed set (docs/walking.md, Session 5);
# keep the reporting seeds (101-130) out of it. NW_SET="NAME=VALUE ..." adds walk --set overrides,
# NW_BIN the binary.
#   scripts/compare_heldout.sh FIRST LAST P CONTROLLER...
set -euo pipefail
FIRST=$1; LAST=$2; P=$3; shift 3
BIN=${NW_BIN:-build/neurowalk}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
set_flags=()
for kv in ${NW_SET:-}; do set_flags+=(--set "$kv"); done
for c in "$@"; do
  "$BIN" probe "$c" --scenario "$ROOT/experiments/lab/walking/heldout/released_20s.toml" --duration 20 \
    --seeds "$FIRST-$LAST" --threads "$P" --json "${set_flags[@]}" | python3 -c '
import json, sys
o = json.load(sys.stdin); s = o["conditions"][0]["summary"]
print(json.dumps({"controller": sys.argv[1], "seeds": s["walks"], "walked": s["whole"],
                  "mean_time_s": round(s["mean_time_s"], 3), "mean_speed_mps": s["mean_speed_mps"]}))' "$c"
done | python3 -c '
import json, sys
rows = sorted((json.loads(l) for l in sys.stdin), key=lambda r: -r["mean_time_s"])
for r in rows: print(json.dumps(r))'
