#!/usr/bin/env python3
"""Random samples around a gait, walked once each: which of them walk slower (lab tool, issue 30;
docs/lab/walking_rungs.md, Session 28, "A slower gait by random samples").

Samples --samples controllers around CONTROLLER (each parameter uniform within +-r x its box, r =
--radius, clipped to the box; --seed draws them), walks each once (the scenario, --walk-seed,
--duration, exact solver, physical leg contacts) and prints one JSON line per sample: time walked,
mean speed, late speed (the COM's over the second half of the walk, past the start's transient),
mean torso pitch, mean step time and the parameters. The slowest are those of the lowest late
speed among the samples that walked the whole duration. The parameters are a campaign config's
[free] table without the speed laws' .L/.M terms and the walking start's start.* (the same set as
speed_window.py). Sampled values are rounded to 9 significant digits before they are walked and
written, so that a written controller walks exactly what its sample walked.

With --keep K it writes the K slowest samples that walked the whole duration (OUT_rankR_sampleN.toml,
the base file with the sample's values) for the next round, or for a longer check:

    python3 experiments/lab/walking/analysis/speed_scan.py C.toml --config experiments/lab/walking/rungs/rung1n.toml \
        --scenario S.toml --radius 0.12 --samples 200 --seed 2 --keep 3 --out /tmp/round1

Needs python3 (Debian's) and a built neurowalk (--neurowalk, default build/neurowalk).
"""
import argparse
import json
import os
import random
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from speed_window import read_boxes, read_values, walk_command  # noqa: E402


def write_controller(base, values, path, note):
    lines = []
    for line in open(base):
        m = re.match(r'"([^"]+)"\s*=\s*([-0-9.eE+]+)(.*)', line)
        if m and m.group(1) in values:
            line = f'"{m.group(1)}" = {values[m.group(1)]!r}{m.group(3)}\n'
        lines.append(line)
    text = "".join(lines)
    text = re.sub(r"^description = .*$", lambda _: f"description = '{note}'", text, count=1, flags=re.M)
    open(path, "w").write(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("controller")
    ap.add_argument("--config", required=True, help="campaign config whose [free] boxes span the samples")
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--radius", type=float, default=0.1, help="half-width of the uniform draw, share of each box")
    ap.add_argument("--samples", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1, help="draws the samples")
    ap.add_argument("--walk-seed", type=int, default=11, help="the episode seed of every walk")
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--keep", type=int, default=0, help="write the K slowest whole walkers")
    ap.add_argument("--out", default="scan", help="prefix of the written controllers")
    ap.add_argument("--neurowalk", default="build/neurowalk")
    a = ap.parse_args()
    if not 0 < a.radius <= 1 or a.samples < 1:
        sys.exit("speed_scan.py: --radius must be in (0, 1] and --samples at least 1")
    boxes, base = read_boxes(a.config), read_values(a.controller)
    missing = [p for p in boxes if p not in base]
    if missing:
        sys.exit(f"speed_scan.py: {a.controller} lacks {', '.join(missing)} (of {a.config}'s [free])")
    rng = random.Random(a.seed)
    samples = []
    for _ in range(a.samples):
        s = {}
        for p, (lo, hi) in boxes.items():
            w = a.radius * (hi - lo)
            s[p] = float(f"{min(hi, max(lo, base[p] + rng.uniform(-w, w))):.9g}")
        samples.append(s)

    def walk(k):
        with tempfile.NamedTemporaryFile(suffix=".csv") as rec:
            cmd = walk_command(a.neurowalk, a.controller, a.scenario, a.walk_seed, a.duration, samples[k])
            cmd += ["--record", rec.name, "--record-rate", "10"]
            out = subprocess.run(cmd, capture_output=True, text=True)
            try:
                j = json.loads(out.stdout)
            except json.JSONDecodeError:
                return {"sample": k, "error": out.stderr.strip()[-300:], "params": samples[k]}
            late = None
            with open(rec.name) as f:
                head = f.readline().strip().split(",")
                t_col, x_col = head.index("t_s"), head.index("com_x_m")
                pts = [(float(r[t_col]), float(r[x_col])) for r in (line.split(",") for line in f)]
            half = [p for p in pts if p[0] >= j["time_s"] / 2]
            if len(half) > 1 and half[-1][0] > half[0][0]:
                late = (half[-1][1] - half[0][1]) / (half[-1][0] - half[0][0])
        return {"sample": k, "time_s": j["time_s"], "speed_mps": j["mean_speed_mps"], "late_speed_mps": late,
                "pitch_rad": j["mean_torso_pitch_rad"], "step_s": j.get("mean_step_time_s"),
                "params": samples[k]}

    rows = []
    with ThreadPoolExecutor(max(1, a.threads)) as ex:
        for row in ex.map(walk, range(a.samples)):
            rows.append(row)
            print(json.dumps(row), flush=True)
    whole = sorted((r for r in rows if r.get("time_s", 0) >= a.duration - 1e-9), key=lambda r: r["late_speed_mps"])
    print(f"# {len(whole)} of {a.samples} walked {a.duration:g} s; slowest: "
          + ", ".join(f"sample {r['sample']} {r['late_speed_mps']:.3f} m/s" for r in whole[:5]), file=sys.stderr)
    for rank, r in enumerate(whole[: a.keep]):
        path = f"{a.out}_rank{rank}_sample{r['sample']}.toml"
        note = (f"speed_scan.py sample {r['sample']} (seed {a.seed}, radius {a.radius:g}) around "
                f"{os.path.basename(a.controller)}: {r['late_speed_mps']:.3f} m/s over the second half of {a.duration:g} s")
        write_controller(a.controller, r["params"], path, note)
        print(f"# wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
