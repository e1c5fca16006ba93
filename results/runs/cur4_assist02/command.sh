build/neurowalk campaign run experiments/walking_stages/stage4_assist02.toml --out results/runs/cur4_assist02 --threads 2
