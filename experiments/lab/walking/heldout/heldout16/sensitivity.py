#!/usr/bin/env python3
"""One-at-a-time sensitivity of a controller's walk to its free parameters (docs/walking.md, Session 16).

usage: sensitivity.py CONTROLLER STAGE_CONFIG [SCENARIO] [--seeds 201,202,203] [--binary build/neurowalk]

For each parameter of STAGE_CONFIG's [free] table: the controller's value moved by -10 % and +10 %
of the parameter's range (clipped to the range), the mean time walked and stride time jitter over
the seeds (released 14 s held-out scenario at v_ref 0.9 from the 0.65 m/s start by default).
Prints one line per parameter: name, value, [(value-, time, jitter), (value+, time, jitter)].
"""
import argparse, json, re, subprocess, tomllib

ap = argparse.ArgumentParser()
ap.add_argument("controller")
ap.add_argument("config")
ap.add_argument("scenario", nargs="?", default="experiments/lab/walking/heldout/heldout15/rel_v0.90_s0.65.toml")
ap.add_argument("--seeds", default="201,202,203")
ap.add_argument("--binary", default="build/neurowalk")
a = ap.parse_args()
free = tomllib.load(open(a.config, "rb"))["free"]
text = open(a.controller).read()
seeds = [int(s) for s in a.seeds.split(",")]

def value(name):
    return float(re.search(r'^"%s" = ([^ #\n]+)' % re.escape(name), text, re.M).group(1))

def walk(sets):
    ts, jt = [], []
    for s in seeds:
        cmd = [a.binary, "walk", "--controller", a.controller, "--scenario", a.scenario,
               "--leg-collisions", "physical", "--seed", str(s), "--json"]
        for k, v in sets:
            cmd += ["--set", "%s=%r" % (k, v)]
        r = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
        ts.append(r["time_s"])
        jt.append(r["mean_stride_time_jitter_s"] if r["mean_stride_time_jitter_s"] is not None else 1.0)
    return sum(ts) / len(ts), sum(jt) / len(jt)

print("base", walk([]), flush=True)
for name, (lo, hi) in free.items():
    x, out = value(name), []
    for sgn in (-1, 1):
        y = min(hi, max(lo, x + sgn * 0.1 * (hi - lo)))
        out.append((round(y, 4),) + tuple(round(v, 3) for v in walk([(name, y)])))
    print(name, round(x, 4), out, flush=True)
