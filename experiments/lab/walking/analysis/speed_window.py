#!/usr/bin/env python3
"""How slow (or fast) can a gait family walk? A continuation along the local speed gradient (lab
tool, issue 30; docs/lab/walking_rungs.md, Session 27, "The gait family's speed window").

At a fixed command (the scenario's v_ref; at the speed laws' centre the laws' linear terms do not
matter), each stage samples --samples controllers around the current point (uniform, +-w per
parameter, w = --scale x the parameter's box), walks each once (--seed, --duration), fits the walking
speed linearly on the parameters of those that did not fall, and steps along the fitted gradient
(towards slower walking with --direction down) by 0.5, 1, 1.5 and 2 w, keeping the longest step
that still walks the whole duration. It stops when no step walks (the edge of the family's speed
window) or after --stages. The parameters are those of a campaign config's [free] table without
the speed laws' .L/.M terms and the walking start's start.* (they shape only the first steps),
their boxes taken from it (plus --extra NAME=LO:HI).

    python3 experiments/lab/walking/analysis/speed_window.py CONTROLLER.toml \
        --config experiments/lab/walking/rungs/rung1m.toml \
        --scenario experiments/lab/walking/rungs/rung1_quiet.toml --direction down

Each stage prints its steps and a JSON line (stage, speed, torso pitch, step time, the parameters).
Needs python3-numpy (Debian) and a built neurowalk (--neurowalk, default build/neurowalk).
"""
import argparse
import json
import random
import re
import subprocess
import sys

import numpy as np


def read_boxes(config):
    boxes = {}
    in_free = False
    for line in open(config):
        s = line.strip()
        if s.startswith("["):
            in_free = s == "[free]"
            continue
        m = re.match(r'"([^"]+)"\s*=\s*\[\s*([-0-9.eE+]+)\s*,\s*([-0-9.eE+]+)\s*\]', s)
        if in_free and m and not re.search(r"\.(L|M)$", m.group(1)) and not m.group(1).startswith("start."):
            boxes[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    return boxes


def read_values(controller):
    values = {}
    for line in open(controller):
        m = re.match(r'"([^"]+)"\s*=\s*([-0-9.eE+]+)', line)
        if m:
            values[m.group(1)] = float(m.group(2))
    return values


def walk_command(neurowalk, controller, scenario, seed, duration, sets):
    """The `neurowalk walk --json` command of one quiet probe walk (exact solver, physical leg
    contacts) with the parameters `sets` (name -> value) set on the controller."""
    cmd = [neurowalk, "walk", "--controller", controller, "--scenario", scenario, "--seed", str(seed),
           "--solver", "exact", "--leg-collisions", "physical", "--duration", str(duration), "--json"]
    for n, v in sets.items():
        cmd += ["--set", f"{n}={v!r}"]
    return cmd


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("controller")
    ap.add_argument("--config", required=True, help="campaign config whose [free] boxes span the search")
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--extra", nargs="*", default=[], help="more parameters, NAME=LO:HI")
    ap.add_argument("--direction", choices=["down", "up"], default="down")
    ap.add_argument("--samples", type=int, default=60)
    ap.add_argument("--stages", type=int, default=12)
    ap.add_argument("--scale", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=11, help="the walks' seed")
    ap.add_argument("--sample-seed", type=int, default=11, help="seed of the perturbations")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--neurowalk", default="build/neurowalk")
    a = ap.parse_args()

    boxes = read_boxes(a.config)
    for e in a.extra:
        name, rng_ = e.split("=")
        lo, hi = rng_.split(":")
        boxes[name] = (float(lo), float(hi))
    values = read_values(a.controller)
    names = [n for n in boxes if n in values]
    missing = [n for n in boxes if n not in values]
    if missing:
        sys.exit(f"{a.controller}: no value for {', '.join(missing)}")
    w = np.array([(boxes[n][1] - boxes[n][0]) * a.scale for n in names])

    def clamp(n, v):
        return min(boxes[n][1], max(boxes[n][0], v))

    def walk(p):
        cmd = walk_command(a.neurowalk, a.controller, a.scenario, a.seed, a.duration, {n: p[n] for n in names})
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(r.stderr)
        return json.loads(r.stdout)

    rng = random.Random(a.sample_seed)
    sign = -1.0 if a.direction == "down" else 1.0
    cur = {n: values[n] for n in names}
    d0 = walk(cur)
    print(f"start: fell {d0['fell']} speed {d0['mean_speed_mps']:.3f} pitch {d0['mean_torso_pitch_rad']:.3f}", flush=True)
    for st in range(a.stages):
        X, y = [], []
        for _ in range(a.samples):
            p = {n: clamp(n, cur[n] + rng.uniform(-wi, wi)) for n, wi in zip(names, w)}
            d = walk(p)
            if not d["fell"]:
                X.append([(p[n] - cur[n]) / wi for n, wi in zip(names, w)])
                y.append(d["mean_speed_mps"])
        if len(y) < len(names) // 2 + 2:
            print(f"stage {st}: only {len(y)} of {a.samples} samples walk; stop", flush=True)
            break
        g = np.linalg.lstsq(np.c_[np.ones(len(y)), np.array(X)], np.array(y), rcond=None)[0][1:]
        u = g / np.linalg.norm(g)
        kept = None
        for t in (0.5, 1.0, 1.5, 2.0):
            p = {n: clamp(n, cur[n] + sign * t * ui * wi) for n, ui, wi in zip(names, u, w)}
            d = walk(p)
            print(f"stage {st} step {t}: fell {d['fell']} at {d['time_s']:.2f} s, speed {d['mean_speed_mps']:.3f},"
                  f" pitch {d['mean_torso_pitch_rad']:.3f}", flush=True)
            if d["fell"]:
                break
            kept = (p, d)
        if kept is None:
            print(f"stage {st}: no step walks; the edge is near {d0['mean_speed_mps']:.3f} m/s", flush=True)
            break
        cur, d0 = kept
        top = sorted(zip(names, g / np.linalg.norm(g)), key=lambda t: -abs(t[1]))[:4]
        print(json.dumps({"stage": st, "whole_samples": len(y), "speed": d0["mean_speed_mps"],
                          "pitch": d0["mean_torso_pitch_rad"], "step_s": d0["mean_step_time_s"],
                          "gradient_top": {n: round(v, 3) for n, v in top}, "p": cur}), flush=True)


if __name__ == "__main__":
    main()
