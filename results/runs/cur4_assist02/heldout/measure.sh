#!/bin/bash
# measure.sh CONTROLLER SCALE TAG  -> /tmp/fc/TAG_SCALE.jsonl and summary
C=$1; S=$2; T=$3; cd /work/main
out=/tmp/fc/${T}_$S.jsonl; : > $out
for N in $(seq 101 110); do
  if [ "$S" = "0.0" ]; then build/neurowalk walk --controller $C --scenario /tmp/fc/sc_0.0.toml --duration 20 --seed $N --json > /tmp/fc/one.json 2>/dev/null
  else build/neurowalk walk --controller $C --scenario /tmp/fc/sc_$S.toml --lateral-assist --duration 20 --seed $N --json > /tmp/fc/one.json 2>/dev/null; fi
  python3 -c "import json,sys; d=json.load(open('/tmp/fc/one.json')); d['seed']=$N; print(json.dumps(d))" >> $out
done
