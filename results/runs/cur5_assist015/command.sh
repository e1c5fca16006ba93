build/neurowalk campaign run experiments/lab/walking/stages/stage5_assist015.toml --out results/runs/cur5_assist015 --threads 2
