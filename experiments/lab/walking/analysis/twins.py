#!/usr/bin/env python3
"""How two nearly equal walks separate (lab tool, issue 30; docs/lab/walking_rungs.md, Session 24).

Reads two trajectory CSVs of the same controller and scenario whose starts differ by a tiny amount
(for example the scenario's `start_speed_mps` 0.65 and 0.650000001), both written by
`neurowalk walk --record FILE --record-rate 1000`, and prints:
- the largest difference of the joint angles and the base position (log10, in the files' units)
  every 20 ms and at every contact change of the first walk, until it exceeds --until;
- for the first --jumps times that difference grows by more than a factor of 10 within 10 ms, the
  recorded columns whose difference grew most there (the largest difference within those 10 ms
  against the one before: muscle forces c_F_*, contact forces, ...).

    neurowalk walk --controller C.toml --scenario S.toml --seed 11 --solver exact --leg-collisions physical \\
        --duration 12 --record /tmp/a.csv --record-rate 1000
    neurowalk walk ... --scenario S_perturbed.toml ... --record /tmp/b.csv --record-rate 1000
    python3 experiments/lab/walking/analysis/twins.py /tmp/a.csv /tmp/b.csv

The CSV holds about 6 significant digits, so differences below about 1e-6 read as 0 (-inf here).
Needs python3-numpy (Debian).
"""
import argparse

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--until", type=float, default=1e-2, help="stop once the difference exceeds this (default 1e-2)")
    ap.add_argument("--jumps", type=int, default=3, help="explain this many jumps (default 3)")
    a_ = ap.parse_args()
    a = np.genfromtxt(a_.a, delimiter=",", names=True)
    b = np.genfromtxt(a_.b, delimiter=",", names=True)
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    t = a["t_s"]
    dt = t[1] - t[0]
    cols = [c for c in a.dtype.names if c.startswith("q_")] + ["base_x_m", "base_y_m", "base_z_m"]
    sep = np.max(np.abs(np.stack([a[c] - b[c] for c in cols])), axis=0)
    with np.errstate(divide="ignore"):
        lg = np.log10(sep)
    events = [""] * n
    for side in ("r", "l"):
        c = a["contact_" + side]
        for i in np.flatnonzero(np.diff(c)) + 1:
            events[i] += ("%s down " if c[i] > 0.5 else "%s up ") % side
    every = max(1, int(round(0.02 / dt)))
    end = n
    for i in range(n):
        if events[i] or i % every == 0:
            print("%8.3f s  %7.2f  %s" % (t[i], lg[i], events[i]))
        if sep[i] > a_.until:
            end = i
            break
    # jumps: a factor of 10 within 10 ms
    w = max(1, int(round(0.01 / dt)))
    others = [c for c in a.dtype.names if c != "t_s"]
    shown, i = 0, w
    while i < end and shown < a_.jumps:
        if sep[i - w] > 0 and sep[i] > 10 * sep[i - w]:
            grown = sorted(((np.max(np.abs(a[c][i - w + 1:i + 1] - b[c][i - w + 1:i + 1])) - abs(a[c][i - w] - b[c][i - w]), c)
                            for c in others), reverse=True)
            print("jump at %.3f s (%.1e -> %.1e): %s" % (t[i], sep[i - w], sep[i],
                  ", ".join("%s +%.3g" % (c, g) for g, c in grown[:5])))
            shown += 1
            i += w
        i += 1


if __name__ == "__main__":
    main()
