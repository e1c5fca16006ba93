#!/bin/bash
# A neurowalk campaign on N nodes under Slurm (README.md beside this file): starts it, or resumes it
# when its folder already holds one, with one MPI rank per node and a thread per allocated core.
# Ten minutes before the time limit rank 0 is asked to stop: it finishes and checkpoints the job
# iterations in flight, exits 128 + N, and the job requeues itself; the next start resumes.
#
#   sbatch --nodes=4 --cpus-per-task=32 experiments/cluster/campaign.sbatch CONFIG DIR
#
# NW: the binary (default build/neurowalk); LAUNCHER: srun (default) or mpirun; SRUN_MPI: srun's
# --mpi plugin (default pmix). Give the grace period (--signal's 600 s) at least one job iteration.
#SBATCH --job-name=neurowalk
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=16
#SBATCH --time=12:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=neurowalk-%x-%j.log
#SBATCH --signal=B:USR1@600

set -uo pipefail
CONFIG=${1:?usage: sbatch campaign.sbatch CONFIG DIR}
DIR=${2:?usage: sbatch campaign.sbatch CONFIG DIR}
NW=${NW:-build/neurowalk}
LAUNCHER=${LAUNCHER:-srun}
THREADS=${SLURM_CPUS_PER_TASK:-1}

if [ -f "$DIR/campaign.json" ]; then
  args=(campaign resume "$DIR")
else
  args=(campaign run "$CONFIG" --out "$DIR")
fi
args+=(--mpi --threads "$THREADS" --progress-interval 300)
echo "$(date -u +%FT%TZ) job ${SLURM_JOB_ID:-?} (restart ${SLURM_RESTART_COUNT:-0}): $NW ${args[*]} on ${SLURM_NNODES:-?} nodes"

if [ "$LAUNCHER" = mpirun ]; then
  # mpirun passes SIGUSR1 on to every rank (a SIGTERM it would follow with a SIGKILL after 1 s)
  stop_signal=USR1
  mpirun -np "${SLURM_NTASKS:-1}" --bind-to none "$NW" "${args[@]}" &
else
  # srun passes SIGTERM on to every task; the workers ignore it and wait for rank 0's end
  stop_signal=TERM
  srun --mpi="${SRUN_MPI:-pmix}" --cpus-per-task="$THREADS" --cpu-bind=none --kill-on-bad-exit=1 "$NW" "${args[@]}" &
fi
pid=$!

stopping=0
on_time_limit() {
  echo "$(date -u +%FT%TZ) time limit near: asking the campaign to checkpoint and stop"
  stopping=1
  kill -s "$stop_signal" "$pid" 2>/dev/null
}
trap on_time_limit USR1

rc=0
wait "$pid" || rc=$?
while kill -0 "$pid" 2>/dev/null; do  # a trapped signal ends `wait` early: wait for the real exit
  rc=0
  wait "$pid" || rc=$?
done

echo "$(date -u +%FT%TZ) campaign exited with $rc"
if [ "$rc" -eq 0 ]; then
  echo "campaign complete: $DIR/final.csv"
elif [ "$stopping" -eq 1 ] && [ "$rc" -gt 128 ]; then
  echo "requeueing job $SLURM_JOB_ID; it resumes from the checkpoints"
  scontrol requeue "$SLURM_JOB_ID"
fi
exit "$rc"
