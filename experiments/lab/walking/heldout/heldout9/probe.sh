#!/bin/bash
# usage: probe.sh CONTROLLER SCEN [extra walk args]; over seeds 201-206 (SEEDS="..." to change):
# mean time walked, each seed's time, leg contacts and scuffs in all, mean speed, mean speed-tracking
# error (1 s windows; walks without one left out), mean step time, torso pitch,
# the stride jitters (walks with a compared stride), and (under the assist) the roll and yaw springs' mean torques.
C=$1; S=$2; shift 2
cd "$(dirname "$0")/../../.."
for s in ${SEEDS:-201 202 203 204 205 206}; do ./build/neurowalk walk --controller $C --scenario $S --leg-collisions physical --seed $s --json "$@"; done | python3 -c '
import sys,json
txt=sys.stdin.read(); dec=json.JSONDecoder(); i=0; rs=[]
while i<len(txt):
    while i<len(txt) and txt[i].isspace(): i+=1
    if i>=len(txt): break
    o,i=dec.raw_decode(txt,i); rs.append(o)
n=len(rs)
if n == 0: sys.exit("probe.sh: no walk result (see the walk errors above)")
t=[r["time_s"] for r in rs]
te=[r["mean_speed_error_mps"] for r in rs if r.get("mean_speed_error_mps") is not None]
line="mean %.2f s [%s] contacts %d scuffs %d speed %.2f track %.2f step %.2f s pitch %.2f" % (sum(t)/n, " ".join("%.1f"%x for x in t),
    sum(r["leg_collisions"] for r in rs), sum(r.get("scuffs", 0) for r in rs), sum(r["mean_speed_mps"] for r in rs)/n,
    sum(te)/len(te) if te else float("nan"),
    sum((r["mean_step_time_s"] or 0) for r in rs)/n, sum(r["mean_torso_pitch_rad"] for r in rs)/n)
jt=[r["mean_stride_time_jitter_s"] for r in rs if r.get("mean_stride_time_jitter_s") is not None]
jv=[r["mean_stride_speed_jitter_mps"] for r in rs if r.get("mean_stride_speed_jitter_mps") is not None]
if jt: line+=" jitter %.3f s %.3f m/s" % (sum(jt)/len(jt), sum(jv)/len(jv))
if all("assist" in r for r in rs):
    line+=" roll %.2f N m yaw %.2f N m" % (sum(r["assist"]["mean_roll_Nm"] for r in rs)/n, sum(r["assist"]["mean_yaw_Nm"] for r in rs)/n)
print(line)'
