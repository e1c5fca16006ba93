# gen_stage.py STAGE1_CONFIG PREV_BEST_TOML OUT NAME SEED SCALE ITER BASE_REL HALF_FRAC
# Writes a campaign config whose [free] windows are centred on PREV_BEST's values, half-width =
# HALF_FRAC x the stage-1 window width, clipped to the parameter's registered range.
import sys, re, tomllib
cfg_path, prev, out, name, seed, scale, iters, base_rel, frac = sys.argv[1:10]
frac = float(frac)
cfg = tomllib.load(open(cfg_path, 'rb'))
best = tomllib.load(open(prev, 'rb'))['params']
# registered ranges from the controller file's comments ("name" = v  # [lo, hi] ...)
reg = {}
for l in open(prev):
    m = re.match(r'"([^"]+)" = \S+\s+# \[([^,]+), ([^\]]+)\]', l)
    if m: reg[m.group(1)] = (float(m.group(2)), float(m.group(3)))
lines = []
for k, (lo, hi) in cfg['free'].items():
    v = float(best[k]); h = frac * (hi - lo)
    rlo, rhi = reg[k]  # clipped to the registered range (a window may leave the stage-1 window)
    a, b = max(rlo, v - h), min(rhi, v + h)
    lines.append(f'"{k}" = [{a:.6g}, {b:.6g}]  # previous best {v:.6g}')
txt = open(cfg_path).read()
head = txt.split('\n[free]\n')[0] + '\n'
tail = '[optimizer]\n' + txt.split('\n[optimizer]\n')[1]
head = re.sub(r'^name = .*$', f'name = "{name}"', head, flags=re.M)
head = re.sub(r'^seed = .*$', f'seed = {seed}', head, flags=re.M)
head = re.sub(r'^lateral_assist_scale = .*$', f'lateral_assist_scale = {scale}', head, flags=re.M)
if float(scale) == 0.0:
    head = re.sub(r'^lateral_assist = true', 'lateral_assist = false', head, flags=re.M)
head = re.sub(r'^base = .*$', f'base = "{base_rel}"', head, flags=re.M)
tail = re.sub(r'^iterations = .*$', f'iterations = {iters}', tail, flags=re.M)
# drop stage-1 header comment; caller prepends its own
head = '\n'.join(l for l in head.split('\n') if not l.startswith('#') or l.startswith('# stage 1 (') or l.startswith('# collisions') or l.startswith('# comfort'))
hdr = open(out + '.hdr').read() if len(sys.argv) < 11 else ''
open(out, 'w').write(hdr + head.lstrip('\n') + '[free]\n' + '\n'.join(lines) + '\n\n' + tail)
