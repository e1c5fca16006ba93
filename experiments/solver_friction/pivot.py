#!/usr/bin/env python3
"""How far the stance feet turn on the ground under each ODE solver setting (docs/physics.md,
"Friction in walking"; docs/walking.md, "Session 12").

usage: experiments/solver_friction/pivot.py [--controller FILE] [--scenario FILE] [--out CSV]
       (from the repository root, after `make build`)

For each solver setting, runs the controller's first 1.25 s on seeds 201-206 (recorded at 200 Hz)
and reports the mean |yaw change| of a foot over each loaded stance (spans of at least 0.15 s with
the foot's vertical force above 50 N inside that window; the walking start's first stance
included), the largest such change, the foot's mean |yaw rate| while loaded and flat (heel and
toe within 1 cm of the ground) and while loaded on an edge (heel or toe up), the flat share of the
loaded time, and the
wall time per simulated second relative to the first setting (one run, same load); then the time
walked on seeds 201-212 (stops at a fall, at most the scenario's duration).
"""
import argparse
import csv
import json
import math
import os
import subprocess
import tempfile

LOAD_N = 50.0  # a foot counts as in stance while its vertical force exceeds this [N]
SOLE_UP_M = 0.01  # heel or toe higher than this: the foot stands on an edge, not flat
SETTINGS = [
    ("quickstep-10", ["--iterations", "10"]),
    ("quickstep-20", ["--iterations", "20"]),
    ("quickstep-50", ["--iterations", "50"]),
    ("quickstep-200", ["--iterations", "200"]),
    ("quickstep-10 spin 0.01", ["--iterations", "10", "--spin-friction", "0.01"]),
    ("worldstep", ["--solver", "worldstep"]),
    ("quickstep-10 anchored", ["--iterations", "10", "--friction", "anchored"]),
    ("quickstep-20 anchored", ["--iterations", "20", "--friction", "anchored"]),
    ("worldstep anchored", ["--solver", "worldstep", "--friction", "anchored"]),
]


def walk(args, extra):
    out = subprocess.run(["./build/neurowalk", "walk", "--controller", args.controller, "--scenario",
                          args.scenario, "--leg-collisions", "physical", "--json"] + extra,
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def sole(r, side):
    heel, toe = float(r["p_%s_heel_z_m" % side]), float(r["p_%s_toe_z_m" % side])
    return "flat" if heel < SOLE_UP_M and toe < SOLE_UP_M else "edge"


def stance_turns(path, rates):
    """Per loaded stance, |yaw change| of the foot; adds |d yaw| and time per sole state to rates."""
    rows = list(csv.DictReader(open(path)))
    turns = []
    for side in "rl":
        start = None
        for i, r in enumerate(rows + [None]):
            on = r is not None and float(r["f%s_z_N" % side]) > LOAD_N
            if on and start is not None:
                d = float(r["foot%s_yaw_rad" % side]) - float(rows[i - 1]["foot%s_yaw_rad" % side])
                acc = rates[sole(r, side)]
                acc[0] += abs(math.atan2(math.sin(d), math.cos(d)))
                acc[1] += float(r["t_s"]) - float(rows[i - 1]["t_s"])
            if on and start is None:
                start = i
            elif not on and start is not None:
                a, b = rows[start], rows[i - 1]
                if float(b["t_s"]) - float(a["t_s"]) >= 0.15:
                    d = float(b["foot%s_yaw_rad" % side]) - float(a["foot%s_yaw_rad" % side])
                    turns.append(abs(math.atan2(math.sin(d), math.cos(d))))
                start = None
    return turns


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--controller", default="results/reference/straight_released_13z.toml")
    p.add_argument("--scenario", default="experiments/lab/walking/heldout/heldout10/rel_all_lat0.3.toml")
    p.add_argument("--out", default="results/solver_friction/pivot.csv")
    args = p.parse_args()
    rows = []
    base_cost = None
    with tempfile.TemporaryDirectory() as tmp:
        for name, extra in SETTINGS:
            turns, wall, sim = [], 0.0, 0.0
            rates = {"flat": [0.0, 0.0], "edge": [0.0, 0.0]}
            for seed in range(201, 207):
                rec = os.path.join(tmp, "r.csv")
                r = walk(args, extra + ["--seed", str(seed), "--duration", "1.25", "--keep-going",
                                        "--record", rec, "--record-rate", "200"])
                turns += stance_turns(rec, rates)
                wall += r["wall_s"]
                sim += r["time_s"]
            times = [walk(args, extra + ["--seed", str(s)])["time_s"] for s in range(201, 213)]
            cost = wall / sim
            base_cost = base_cost or cost
            rows.append({"setting": name, "stances": len(turns),
                         "mean_turn_rad": "%.3f" % (sum(turns) / len(turns)),
                         "max_turn_rad": "%.3f" % max(turns),
                         "flat_yaw_rate_radps": "%.3f" % (rates["flat"][0] / rates["flat"][1]),
                         "edge_yaw_rate_radps": "%.3f" % (rates["edge"][0] / rates["edge"][1]),
                         "flat_share": "%.2f" % (rates["flat"][1] / (rates["flat"][1] + rates["edge"][1])),
                         "cost_vs_first": "%.2f" % (cost / base_cost),
                         "mean_time_walked_s": "%.2f" % (sum(times) / len(times)),
                         "times_s": " ".join("%.1f" % t for t in times)})
            print(" | ".join(str(v) for v in rows[-1].values()), flush=True)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
