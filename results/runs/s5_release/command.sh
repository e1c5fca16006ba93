#!/bin/sh
# Stage 5: lateral assist released, walking start with a 0.3 m/s lateral velocity towards the stance
# foot, 0.65 m/s, from the stage-4 best. Resumable: rerun the same command.
cd "$(dirname "$0")/../../.." && exec build-walk/neurowalk walk-tune --controller results/runs/s5_release/base.toml \
  --params results/runs/s5_release/params.txt --out results/runs/s5_release --v-ref 0.65 --duration 10 \
  --swarm 16 --pso-iterations 40 --trials 1 --seed 6 --start walking --start-lateral-speed 0.3
