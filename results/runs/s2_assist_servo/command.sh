#!/bin/sh
# Stage 2: lateral assist with the leg roll/yaw joints servoed (lat.torque_mode = 0, the authors'
# configuration), walking start, 0.65 m/s. Resumable: rerun the same command.
cd "$(dirname "$0")/../../.." && exec build-walk/neurowalk walk-tune --controller results/runs/s2_assist_servo/base.toml \
  --params results/runs/s2_assist_servo/params.txt --out results/runs/s2_assist_servo --v-ref 0.65 --duration 10 \
  --swarm 20 --pso-iterations 40 --trials 1 --seed 3 --start walking --lateral-assist
