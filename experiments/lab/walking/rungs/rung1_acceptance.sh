#!/usr/bin/env bash
# Rung 1's acceptance (issue 30) for CONTROLLER, assist on: (1) 60 s walks at 0.4-0.9 m/s with torque
# noise and pushes under the exact solver and under QuickStep-100, and under the exact solver at foot
# friction 0.7 and 1.0 (the exact solver, not ODE's worldstep, whose friction leaves the pyramid:
# docs/physics.md); (2) without noise or pushes, strides that converge (after each foot's 20th stride, stride
# time and length change by less than 1 %); (3) a push of 40 N for 0.2 s at 10 s, recovered (the walk
# lasts 60 s). Held-out seeds 11-20 (SEEDS to change). Prints each table; exits 1 on any failure.
#   usage: rung1_acceptance.sh CONTROLLER [SEEDS]     (NW = the neurowalk binary, default build/neurowalk)
set -uo pipefail
C=${1:?usage: rung1_acceptance.sh CONTROLLER [SEEDS]}
SEEDS=${2:-11-20}
D=$(cd "$(dirname "$0")" && pwd)
SPEEDS=0.40,0.50,0.60,0.65,0.70,0.80,0.90
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
sed '/^\[pushes\]/,/^\[/{s/^f_max_N = .*/f_max_N = 40.0/; s/^fixed_magnitude = .*//; s/^interval_min_s = .*/interval_min_s = 100.0/; s/^interval_max_s = .*/interval_max_s = 100.0/; s/^start_s = .*/start_s = 10.0/}' "$D/rung1_train.toml" | sed '/^\[pushes\]/a fixed_magnitude = true' > "$tmp/push.toml"
NW=${NW:-$D/../../../../build/neurowalk}
probe() { "$NW" probe "$C" --leg-collisions physical --threads 0 "$@"; }
fail=0
echo "== 1. noise and pushes, two solvers and two frictions, 60 s"
probe --scenario "$D/rung1_train.toml" --speeds $SPEEDS --seeds "$SEEDS" --duration 60 --require-whole \
  --physics 'solver = "exact"' --physics 'solver = "quickstep", quickstep_iterations = 100' \
  --physics 'solver = "exact", foot_friction = 0.7' --physics 'solver = "exact", foot_friction = 1.0' || fail=1
echo "== 2. no noise, no pushes: converged strides"
probe --scenario "$D/rung1_quiet.toml" --speeds $SPEEDS --seeds 11 --duration 60 --require-whole --require-converged \
  --physics 'solver = "exact"' || fail=1
echo "== 3. one 40 N push at 10 s"
probe --scenario "$tmp/push.toml" --speeds 0.65 --seeds "$SEEDS" --duration 60 --require-whole \
  --physics 'solver = "exact"' || fail=1
[ $fail -eq 0 ] && echo "rung 1: PASS" || echo "rung 1: FAIL"
exit $fail
