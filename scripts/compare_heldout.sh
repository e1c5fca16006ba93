#!/usr/bin/env bash
# Compare controllers on the same raw seeds (released, 20 s, v_ref 0.65, walking start; as
# scripts/heldout.sh): one heldout.sh per controller, P at a time, then one line per controller
# sorted by mean time walked. Used to choose among validated candidates of several campaigns on a
# common seed set (docs/walking.md, Session 5); keep the reporting seeds (101-130) out of it.
#   scripts/compare_heldout.sh FIRST LAST P CONTROLLER...
set -euo pipefail
FIRST=$1; LAST=$2; P=$3; shift 3
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
i=0
for c in "$@"; do printf '%s\t%s\n' "$i" "$c"; i=$((i + 1)); done > "$tmp/list"
while IFS=$'\t' read -r k c; do echo "$k $c"; done < "$tmp/list" |
  xargs -P "$P" -n 2 sh -c '"$0"/heldout.sh "$2" 0 '"$FIRST $LAST"' > '"$tmp"'/out_$1.jsonl' "$here"
while IFS=$'\t' read -r k c; do
  python3 - "$tmp/out_$k.jsonl" "$c" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
s = [r for r in rows if "summary" in r][0]["summary"]
print(json.dumps({"controller": sys.argv[2], "seeds": s["seeds"], "walked": s["walked"],
                  "mean_time_s": round(s["mean_time_s"], 3), "mean_speed_mps": s["mean_speed_mps"]}))
PY
done < "$tmp/list" | python3 -c '
import json, sys
rows = sorted((json.loads(l) for l in sys.stdin), key=lambda r: -r["mean_time_s"])
for r in rows: print(json.dumps(r))'
