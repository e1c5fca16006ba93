#!/bin/sh
# Stage 4: as stage 3 but 3 seeds per particle (robustness to torque noise), from the stage-3 best.
cd "$(dirname "$0")/../../.." && exec build-walk/neurowalk walk-tune --controller results/runs/s4_assist_robust/base.toml \
  --params results/runs/s4_assist_robust/params.txt --out results/runs/s4_assist_robust --v-ref 0.65 --duration 10 \
  --swarm 16 --pso-iterations 25 --trials 3 --seed 5 --start walking --lateral-assist
