#!/bin/bash
# usage: probe.sh CONTROLLER SCEN [extra walk args]; prints mean time and contacts over seeds 201-206
C=$1; S=$2; shift 2
cd "$(dirname "$0")/../../.."
for s in ${SEEDS:-201 202 203 204 205 206}; do ./build/neurowalk walk --controller $C --scenario $S --leg-collisions physical --seed $s --json "$@"; done | python3 -c '
import sys,json
txt=sys.stdin.read(); dec=json.JSONDecoder(); i=0; rs=[]
while i<len(txt):
    while i<len(txt) and txt[i].isspace(): i+=1
    if i>=len(txt): break
    o,i=dec.raw_decode(txt,i); rs.append(o)
t=[r["time_s"] for r in rs]; c=[r["leg_collisions"] for r in rs]
print("mean %.2f s  [%s]  contacts %d  speed %.2f" % (sum(t)/len(t), " ".join("%.1f"%x for x in t), sum(c), sum(r["mean_speed_mps"] for r in rs)/len(rs)))'
