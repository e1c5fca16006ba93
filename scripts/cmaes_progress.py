#!/usr/bin/env python3
"""Generation median and best sample cost of CMA-ES campaigns against their episodes (one PNG, gnuplot).

usage: cmaes_progress.py OUT.png LABEL=RUN_DIR [LABEL=RUN_DIR ...]
Reads each RUN_DIR/log.jsonl (one row per generation: median_cost, iteration_best_cost, episodes).
"""
import json, os, subprocess, sys, tempfile

if len(sys.argv) < 3:
    sys.exit(__doc__)
out = sys.argv[1]
series = []
tmpdir = tempfile.TemporaryDirectory()  # the data files, removed at exit
tmp = tmpdir.name
for arg in sys.argv[2:]:
    if "=" not in arg:
        sys.exit("cmaes_progress.py: %r is not LABEL=RUN_DIR" % arg)
    label, run = arg.split("=", 1)
    rows = [json.loads(l) for l in open(os.path.join(run, "log.jsonl")) if l.strip()]
    path = os.path.join(tmp, label + ".dat")
    n = 0
    with open(path, "w") as f:
        for r in rows:
            n += r["episodes"]
            f.write("%d %g %g\n" % (n, r["median_cost"], r["iteration_best_cost"]))
    series.append((label, path))
plots = []
for i, (label, path) in enumerate(series):
    plots.append("'%s' u 1:2 w lp lc %d pt 7 ps 0.5 t '%s median'" % (path, i + 1, label))
    plots.append("'%s' u 1:3 w l lc %d dt 2 t '%s best sample'" % (path, i + 1, label))
script = """set terminal pngcairo size 900,500
set output '%s'
set xlabel 'episodes'
set ylabel 'cost (lower is better)'
set logscale y
set grid
set key outside right
plot %s
""" % (out, ", ".join(plots))
subprocess.run(["gnuplot"], input=script.encode(), check=True)
tmpdir.cleanup()
print("wrote", out)
