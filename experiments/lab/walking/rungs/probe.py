#!/usr/bin/env python3
"""Held-out probe of a rung's controller: walks a scenario at several commanded speeds, seeds and
physics settings (each setting a string of extra `walk` flags) and prints, per setting and speed,
the time walked on each seed, the mean speed after the start and the stride jitters.

usage: probe.py CONTROLLER SCENARIO [--speeds 0.45,0.65,0.85] [--seeds 11-16] [--duration 60]
                [--physics "--solver worldstep" --physics "--solver quickstep --iterations 100"]
                [--jobs 2] [--extra "--no-noise"] [--require-whole] [--require-converged]
With --require-whole / --require-converged it exits 1 unless every walk lasted the duration / every
walk's strides after each foot's 20th changed by less than --converged (1 %) in time and length:
rung 1's acceptance (run_rung1_acceptance.sh).
The scenario's v_ref is replaced by each speed (the walking start runs at the command when the
scenario's start_speed_mps is 0). Held-out seeds are the caller's business: training draws never
use the plain seeds 1-1000 that `walk --seed` takes.
"""
import argparse, concurrent.futures as cf, json, os, re, subprocess, sys, tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "..", ".."))


def seeds_of(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def scenario_at(path, v, tmp):
    text = open(path).read()
    text, n = re.subn(r"(?m)^v_ref\s*=.*$", f"v_ref = {v}", text, count=1)
    if n != 1:
        sys.exit(f"probe.py: {path}: no top-level v_ref line to replace")
    out = os.path.join(tmp, f"scen_{v}.toml")
    with open(out, "w") as f:
        f.write(text)
    return out


def run(args):
    nw, controller, scen, seed, duration, phys, extra = args
    cmd = [nw, "walk", "--controller", controller, "--scenario", scen, "--seed", str(seed),
           "--duration", str(duration), "--leg-collisions", "physical", "--json"] + phys.split() + extra.split()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"probe.py: walk failed ({' '.join(cmd)}): {p.stderr.strip()}")
    return json.loads(p.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("controller")
    ap.add_argument("scenario")
    ap.add_argument("--speeds", default="0.45,0.65,0.85")
    ap.add_argument("--seeds", default="11-16")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--physics", action="append", help="extra walk flags for one physics setting (repeatable)")
    ap.add_argument("--extra", default="", help="extra walk flags for every run")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--nw", default=os.path.join(ROOT, "build", "neurowalk"))
    ap.add_argument("--json", dest="json_out", help="also write every result to this JSON file")
    ap.add_argument("--require-whole", action="store_true", help="exit 1 unless every walk lasts the whole duration")
    ap.add_argument("--require-converged", action="store_true",
                    help="exit 1 unless every walk's late strides (after each foot's 20th) change by less than --converged")
    ap.add_argument("--converged", type=float, default=0.01, help="relative stride time and length change (default 1 %%)")
    a = ap.parse_args()
    physics = a.physics or ["--solver worldstep"]
    speeds = [float(s) for s in a.speeds.split(",")]
    seeds = seeds_of(a.seeds)
    with tempfile.TemporaryDirectory() as tmp:
        scen = {v: scenario_at(a.scenario, v, tmp) for v in speeds}
        jobs = [(a.nw, a.controller, scen[v], s, a.duration, p, a.extra) for p in physics for v in speeds for s in seeds]
        with cf.ThreadPoolExecutor(a.jobs) as ex:
            res = list(ex.map(run, jobs))
    rows, k, full, converged_ok = [], 0, 0, []
    for p in physics:
        for v in speeds:
            rs = res[k:k + len(seeds)]
            k += len(seeds)
            t = [r["time_s"] for r in rs]
            full += sum(1 for r in rs if not r["fell"])
            jt = [r["mean_stride_time_jitter_s"] for r in rs if r.get("mean_stride_time_jitter_s") is not None]
            line = "%-40s v %.2f  walked %s s  mean %.1f  speed %.3f  pitch %.2f" % (
                p, v, " ".join("%.1f" % x for x in t), sum(t) / len(t),
                sum(r["mean_speed_mps"] for r in rs) / len(rs), sum(r["mean_torso_pitch_rad"] for r in rs) / len(rs))
            if jt:
                line += "  jitter %.3f s" % (sum(jt) / len(jt))
            lt = [r["late_stride_time_change_max"] for r in rs if r.get("late_stride_time_change_max") is not None]
            ll = [r["late_stride_length_change_max"] for r in rs if r.get("late_stride_length_change_max") is not None]
            if lt:
                line += "  late stride change max %.2f %% / %.2f %%" % (100 * max(lt), 100 * max(ll))
                converged_ok.append(len(lt) == len(rs) and max(lt) < a.converged and max(ll) < a.converged)
            else:
                converged_ok.append(False)
            print(line, flush=True)
            rows.append({"physics": p, "v_ref": v, "seeds": seeds, "results": rs})
    print("whole walks: %d of %d" % (full, len(res)))
    if a.json_out:
        with open(a.json_out, "w") as f:
            json.dump(rows, f, indent=1)
    ok = True
    if a.require_whole and full < len(res):
        print("FAIL: %d walks fell" % (len(res) - full))
        ok = False
    if a.require_converged and not all(converged_ok):
        print("FAIL: strides not converged below %.2f %% in every row" % (100 * a.converged))
        ok = False
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
