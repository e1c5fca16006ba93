build/neurowalk campaign run experiments/lab/walking/stages/stage6_assist01.toml --out results/runs/cur6_assist01 --threads 2
