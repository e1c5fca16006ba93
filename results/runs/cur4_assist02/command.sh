build/neurowalk campaign run experiments/lab/walking/stages/stage4_assist02.toml --out results/runs/cur4_assist02 --threads 2
