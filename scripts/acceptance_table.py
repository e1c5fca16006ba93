#!/usr/bin/env python3
# Summary of scripts/acceptance.sh's per-episode JSON lines: one {"summary": ...} line per speed on
# stderr and a Markdown table on stdout. A speed "after 5 s" counts only where at least one stride was
# measured after 5 s (an episode that falls just after 5 s has no steady speed).
#   scripts/acceptance_table.py EPISODES.jsonl DURATION
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip() and "summary" not in l]
for r in rows:
    if r.get("stride_length_m") is None:
        r["speed_after_5s"] = None
D = float(sys.argv[2])
def mean(xs):
    xs = [x for x in xs if x is not None]
    return sum(xs) / len(xs) if xs else None
f = lambda x, n=3: "-" if x is None else f"{x:.{n}f}"
print("| v_ref | walked %g s | mean time s | speed after 5 s | max speed error | max heading drift rad | collisions | stride m | period s | swing ratio | torso rad | CoT |" % D)
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for v in dict.fromkeys(r["v_ref"] for r in rows):
    g = [r for r in rows if r["v_ref"] == v]
    walked = sum(1 for r in g if not r["fell"])
    err = None if v == "switch" else max((abs(r["speed_after_5s"] - float(v)) for r in g if r["speed_after_5s"] is not None), default=None)
    drift = max((abs(r["heading_change_rad"]) for r in g if r["heading_change_rad"] is not None), default=None)
    summ = {"v_ref": v, "episodes": len(g), "walked": walked, "mean_time_s": mean(r["time_s"] for r in g),
            "mean_speed_after_5s": mean(r["speed_after_5s"] for r in g), "max_speed_error": err,
            "max_heading_drift_rad": drift, "collisions": sum(r["leg_collisions"] or 0 for r in g),
            "stride_length_m": mean(r["stride_length_m"] for r in g), "stride_period_s": mean(r["stride_period_s"] for r in g),
            "swing_ratio": mean(r["swing_ratio"] for r in g), "torso_pitch_rad": mean(r["torso_pitch_rad"] for r in g),
            "cot": mean(r["cot"] for r in g)}
    print(json.dumps({"summary": summ}), file=sys.stderr)
    print(f"| {v} | {walked}/{len(g)} | {f(summ['mean_time_s'],1)} | {f(summ['mean_speed_after_5s'])} | {f(err)} | {f(drift,2)} | "
          f"{summ['collisions']} | {f(summ['stride_length_m'])} | {f(summ['stride_period_s'])} | {f(summ['swing_ratio'],2)} | "
          f"{f(summ['torso_pitch_rad'],2)} | {f(summ['cot'],2)} |")
