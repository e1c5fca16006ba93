#!/bin/bash
# usage: probe.sh CONTROLLER SCEN [extra walk args]: the held-out probe over seeds 201-206
# (SEEDS="..." to change). Session 9's probe (../heldout9/probe.sh) prints the same mean time,
# per-seed times, contacts and speed, plus the step time, torso pitch and spring torques.
exec "$(dirname "$0")/../heldout9/probe.sh" "$@"
