#!/bin/sh
# Stage 1: lateral assist, walking start, 0.65 m/s. Resumable: rerun the same command.
cd "$(dirname "$0")/../../.." && exec build-walk/neurowalk walk-tune --controller results/runs/s1_assist/base.toml \
  --params results/runs/s1_assist/params.txt --out results/runs/s1_assist --v-ref 0.65 --duration 10 \
  --swarm 16 --pso-iterations 40 --trials 1 --seed 1 --start walking --lateral-assist
