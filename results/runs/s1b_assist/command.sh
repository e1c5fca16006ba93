#!/bin/sh
# Stage 1b: lateral assist, walking start, 0.65 m/s, 2 seeds per particle, from the stage-1 best.
cd "$(dirname "$0")/../../.." && exec build-walk/neurowalk walk-tune --controller results/runs/s1b_assist/base.toml \
  --params results/runs/s1b_assist/params.txt --out results/runs/s1b_assist --v-ref 0.65 --duration 10 \
  --swarm 20 --pso-iterations 40 --trials 2 --seed 2 --start walking --lateral-assist
