#!/usr/bin/env python3
"""Per-step table of a recorded walk (lab tool, issue 30; docs/lab/walking_rungs.md, Session 23).

Reads a trajectory CSV written by `neurowalk walk --record FILE --record-rate 200` (or faster) and
prints, for the steps after --after seconds: how each touchdown's step length covaries with the
state at touchdown, the heel's speeds just before it lands, how often the contacts bounce, the step
lengths' autocorrelation and how far each heel moves once it has struck; with --list N, the last N
steps in time order and how far each step differs from the one 2, 4, 6 or 8 steps before (a gait
on a period-k stride cycle repeats after 2k steps).

    neurowalk walk --controller C.toml --scenario experiments/lab/walking/rungs/rung1_quiet.toml \
        --seed 11 --solver exact --leg-collisions physical --duration 100 --record /tmp/w.csv --record-rate 200
    python3 experiments/lab/walking/analysis/steps.py /tmp/w.csv

Needs python3-numpy (Debian). A touchdown is a foot's contact after more than 0.2 s in the air (as
the engine's strikes); a bounce, a contact of under 0.15 s followed by under 0.1 s in the air.
"""
import argparse

import numpy as np


def segments(flag):
    """(in_contact, first_index, end_index) runs of a 0/1 series."""
    edges = np.flatnonzero(np.diff(flag)) + 1
    starts = np.r_[0, edges]
    ends = np.r_[edges, len(flag)]
    return [(int(flag[a]), a, b) for a, b in zip(starts, ends)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--after", type=float, default=20.0, help="steps after this time [s] (default 20)")
    ap.add_argument("--list", type=int, default=0, metavar="N",
                    help="also print the last N steps in time order (side, length in mm) and, for periods of 2-8 "
                         "steps, the largest change of a step length from the step that many steps before")
    a = ap.parse_args()
    d = np.genfromtxt(a.csv, delimiter=",", names=True)
    t = d["t_s"]
    dt = t[1] - t[0]
    vx_com = np.gradient(d["com_x_m"], t)
    rows, bounces, recontacts, swings = [], 0, 0, 0
    for side, other in (("r", "l"), ("l", "r")):
        segs = segments((d["contact_" + side] > 0.5).astype(int))
        for k, (c, i0, i1) in enumerate(segs):
            if c or (i1 - i0) * dt <= 0.2 or k + 1 >= len(segs) or i1 < 2:
                continue
            swings += 1
            if k + 2 < len(segs) and (segs[k + 1][2] - segs[k + 1][1]) * dt < 0.15 and (segs[k + 2][2] - segs[k + 2][1]) * dt < 0.1:
                bounces += 1
            if k >= 2 and (segs[k - 1][2] - segs[k - 1][1]) * dt < 0.15 and (segs[k - 2][2] - segs[k - 2][1]) * dt < 0.1:
                recontacts += 1
            i = i1  # the first sample in contact
            if t[i] < a.after:
                continue
            hip = "q_%sHipSag_rad" % side.upper()
            rows.append((
                d["p_%s_ankle_x_m" % side][i] - d["p_%s_ankle_x_m" % other][i],  # step length
                vx_com[i],
                (d["p_%s_heel_x_m" % side][i - 1] - d["p_%s_heel_x_m" % side][i - 2]) / dt,  # heel along
                (d["p_%s_heel_z_m" % side][i - 1] - d["p_%s_heel_z_m" % side][i - 2]) / dt,  # heel down
                d[hip][i],
                np.min(d[hip][i0:i]),  # the swing's peak hip flexion (negative = flexed)
                (i1 - i0) * dt,
                d["base_z_m"][i],
                t[i],
                # how far the heel moves along the floor in the 0.2 s after it strikes
                d["p_%s_heel_x_m" % side][min(i + int(round(0.2 / dt)), len(t) - 1)] - d["p_%s_heel_x_m" % side][i],
                1.0 if side == "r" else 0.0,  # the foot that landed
            ))
    r = np.array(rows)
    names = ["COM speed", "heel vx", "heel vz", "hip at touchdown", "peak hip flexion", "swing time", "base height"]
    print("%d steps after %.0f s; step length mean %.4f m, sd %.4f m, min %.4f m" %
          (len(r), a.after, r[:, 0].mean(), r[:, 0].std(), r[:, 0].min()))
    for j, n in enumerate(names, start=1):
        sd = r[:, j].std()
        corr = np.corrcoef(r[:, j], r[:, 0])[0, 1] if sd > 0 else float("nan")
        print("  %-18s mean %8.4f  sd %7.4f  correlation with the step length %5.2f" % (n, r[:, j].mean(), sd, corr))
    print("swings %d: %d touchdowns bounce, %d push-offs touch down again before the swing" % (swings, bounces, recontacts))
    # In time order: a step length's correlation with the next ones. Independent errors of each foot
    # placement give -0.5 at lag 1 and 0 beyond (an error lengthens one step and shortens the next);
    # a slow drift gives positive correlations.
    x = r[np.argsort(r[:, 8]), 0]
    x = x - x.mean()
    ac = [float(np.dot(x[:-k], x[k:]) / np.dot(x, x)) for k in range(1, 5)]
    print("  step length autocorrelation, lags 1-4: " + " ".join("%.2f" % v for v in ac))
    if a.list > 0:
        order = np.argsort(r[:, 8])
        print("  last steps: " + " ".join("%s%.0f" % ("r" if r[k, 10] else "l", 1000 * r[k, 0]) for k in order[-a.list:]))
        x = r[order, 0][-max(a.list, 9):]
        for p in (2, 4, 6, 8):
            print("  period %d steps: largest |L[k] - L[k-%d]| %.1f mm" % (p, p, 1000 * np.max(np.abs(x[p:] - x[:-p]))))
    slide = np.abs(r[:, 9])
    print("  heel travel along the floor in the 0.2 s after the strike: mean %.4f m, max %.4f m" % (slide.mean(), slide.max()))


if __name__ == "__main__":
    main()
