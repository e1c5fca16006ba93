#!/usr/bin/env python3
"""How much the stance feet turn on the ground (docs/walking.md, session 11, "Where the feet pivot").

usage: foot_pivot.py RECORD.csv   (a `walk --record FILE --record-rate 100` recording)

Prints, per foot, the mean change of the foot's and the pelvis's yaw over a stance (contact spans
longer than 0.2 s, the first two skipped) and the hip yaw joint's change; then the foot's mean yaw
rate while in contact by support (single/double) and sole state (flat, toe: heel more than 1 cm up,
heel: toe more than 1 cm up, air: both up), from 0.5 s on.
"""
import csv
import statistics
import sys

rows = list(csv.DictReader(open(sys.argv[1])))
f = lambda x, k: float(x[k])


def edge(x, s):
    h, t = f(x, 'p_%s_heel_z_m' % s), f(x, 'p_%s_toe_z_m' % s)
    if h < 0.01 and t < 0.01:
        return 'flat'
    if h > 0.01 and t < 0.01:
        return 'toe'
    if t > 0.01 and h < 0.01:
        return 'heel'
    return 'air'


for s in 'rl':
    spans, start = [], None
    for i, x in enumerate(rows):
        c = x['contact_' + s] == '1'
        if c and start is None:
            start = i
        if not c and start is not None:
            if i - start > 20:
                spans.append((start, i - 1))
            start = None
    spans = spans[2:]
    if not spans:
        continue
    d = lambda k: [f(rows[b], k) - f(rows[a], k) for a, b in spans]
    foot, pel, hip = d('foot%s_yaw_rad' % s), d('yaw_rad'), d('q_%sHipYaw_rad' % s.upper())
    print('%s: %d stances, foot yaw change %.3f rad (mean |.| %.3f), pelvis %.3f (|.| %.3f), hip yaw |.| %.3f'
          % (s, len(spans), statistics.mean(foot), statistics.mean(map(abs, foot)), statistics.mean(pel),
             statistics.mean(map(abs, pel)), statistics.mean(map(abs, hip))))

dt = f(rows[1], 't_s') - f(rows[0], 't_s')
acc = {}
for i in range(len(rows) - 1):
    x, y = rows[i], rows[i + 1]
    if f(x, 't_s') < 0.5:
        continue
    for s in 'rl':
        if x['contact_' + s] != '1' or y['contact_' + s] != '1':
            continue
        o = 'l' if s == 'r' else 'r'
        k = ('double' if x['contact_' + o] == '1' else 'single', edge(x, s))
        acc.setdefault(k, []).append(abs(f(y, 'foot%s_yaw_rad' % s) - f(x, 'foot%s_yaw_rad' % s)) / dt)
n = sum(len(v) for v in acc.values())
for k, v in sorted(acc.items()):
    print('%-7s %-5s share %.2f  mean |foot yaw rate| %.2f rad/s' % (k[0], k[1], len(v) / n, statistics.mean(v)))
