#!/bin/sh
# Stage 3: lateral assist, torque-mode lateral rules, walking start, 0.65 m/s; sagittal + lateral gains
# from the stage-1 best. Resumable: rerun the same command.
cd "$(dirname "$0")/../../.." && exec build-walk/neurowalk walk-tune --controller results/runs/s3_assist_lat/base.toml \
  --params results/runs/s3_assist_lat/params.txt --out results/runs/s3_assist_lat --v-ref 0.65 --duration 10 \
  --swarm 20 --pso-iterations 40 --trials 1 --seed 4 --start walking --lateral-assist
