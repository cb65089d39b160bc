#!/bin/bash
# Written by `scope slurm` (scope __VERSION__). Submit with:  sbatch __OUT__/__SBATCH_NAME__
# Watch with:  scope status __OUT__
#
__ARRAY_NOTE__# One array task per (arm, run). Task t is run i = t % __RUNS__ of arm ARMS[t / __RUNS__],
# with seed SEEDS[i] = seed_base + i (the seeds `scope compare` uses) and folder
# <out>/<arm>/run-<i>:
__TASK_LINES__#
# __SIGNAL_SECS__ s before the time limit Slurm sends SIGUSR1 to this shell (B:). It is forwarded to
# `scope evolve`, which checkpoints and exits 75; the task then requeues itself and the
# next attempt continues from the checkpoint (`--resume`). SIGTERM/SIGINT (scancel)
# also checkpoint but do not requeue.
#SBATCH --job-name=__JOB_NAME__
#SBATCH --array=__ARRAY_SPEC__
#SBATCH --time=__TIME_LIMIT__
#SBATCH --cpus-per-task=__CPUS__
#SBATCH --ntasks=1
__PARTITION__#SBATCH --signal=B:USR1@__SIGNAL_SECS__
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --chdir=__OUT__
#SBATCH --output=__OUT__/__LOG_DIR__/slurm-%A_%a.out

scope_stop=''     # the signal this shell was sent (USR1, TERM or INT), if any
scope_pending=''  # set by a trap; tells the wait loop to wait again
scope_child=''
scope_forward() {
  scope_stop=$1
  scope_pending=1
  if [ -n "$scope_child" ]; then kill -s "$1" "$scope_child" 2>/dev/null; fi
}
trap 'scope_forward USR1' USR1
trap 'scope_forward TERM' TERM
trap 'scope_forward INT' INT

SCOPE_BIN=__SCOPE_BIN_Q__
OUT=__OUT_Q__
ARMS=(__ARMS__)
METHOD_ARG=(__METHOD_ARG__)
RUNS=__RUNS__
OFFSET=__OFFSET__
ARRAY_TASKS=__ARRAY_TASKS__
SEEDS=(__SEEDS__)

index=${SLURM_ARRAY_TASK_ID:-}
case "$index" in ''|*[!0-9]*) echo "scope.sbatch: not an array task (SLURM_ARRAY_TASK_ID='$index'); submit with sbatch" >&2; exit 2;; esac
if [ "$index" -ge "$ARRAY_TASKS" ]; then
  echo "scope.sbatch: array index $index out of range 0-$(( ARRAY_TASKS - 1 )) of this script (tasks $OFFSET-$(( OFFSET + ARRAY_TASKS - 1 )))" >&2; exit 2
fi
task=$(( OFFSET + index ))
if [ "$task" -ge $(( ${#ARMS[@]} * RUNS )) ]; then
  echo "scope.sbatch: task $task out of range 0-$(( ${#ARMS[@]} * RUNS - 1 ))" >&2; exit 2
fi
arm_k=$(( task / RUNS ))
method=${ARMS[$arm_k]}
run=$(( task % RUNS ))
seed=${SEEDS[$run]}
dir="$OUT/$method/run-$run"
if [ "${METHOD_ARG[$arm_k]}" = 1 ]; then CONFIG="$OUT"/__CONFIG_FILE__; MARG=(--method "$method"); else CONFIG="$OUT/$method/arm.toml"; MARG=(); fi
task_job="${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-}}_${index}"
mkdir -p "$dir" "$OUT/__LOG_DIR__" || exit 1
exec >>"$OUT/__LOG_DIR__/$method-run-$run.log" 2>&1
say() { echo "scope.sbatch: $(date -u +%Y-%m-%dT%H:%M:%SZ) $*"; }
# Rayon would otherwise use every core of the node, not the task's allocation.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-__CPUS__}
checkpoint=no; [ -f "$dir/checkpoint.json" ] && checkpoint=yes
say "start task=$task arm=$method run=$run seed=$seed job=$task_job job_id=${SLURM_JOB_ID:-} restart_count=${SLURM_RESTART_COUNT:-0} host=$(hostname) checkpoint=$checkpoint"

# --resume continues from the checkpoint if there is one, starts the run otherwise and
# leaves a finished run as it is.
"$SCOPE_BIN" evolve --config "$CONFIG" "${MARG[@]}" --seed "$seed" --out "$dir" --resume &
scope_child=$!
if [ -n "$scope_stop" ]; then kill -s "$scope_stop" "$scope_child" 2>/dev/null; fi
# `wait` returns early (>128) when a trapped signal arrives; wait again for the real status.
wait "$scope_child"; rc=$?
while [ -n "$scope_pending" ] && [ "$rc" -gt 128 ]; do
  scope_pending=''
  wait "$scope_child"; r=$?
  [ "$r" -eq 127 ] && break  # already collected: rc stands
  rc=$r
done

requeue() {
  say "$1; requeueing $task_job (restart_count=${SLURM_RESTART_COUNT:-0})"
  if scontrol requeue "$task_job"; then exit 0; fi
  say "scontrol requeue $task_job failed; the checkpoint is kept, resubmit to continue"
  exit 75
}
case "$rc" in
  0) say "finished"; exit 0 ;;
  75)
    if [ "$scope_stop" = USR1 ]; then requeue "checkpointed (exit 75) on the time-limit warning"; fi
    say "checkpointed (exit 75) on SIG${scope_stop:-?}; not requeued"; exit 75 ;;
  *)
    # Killed by the forwarded USR1 before it could install its handler: nothing is lost
    # either, the next attempt resumes from the last checkpoint.
    if [ "$scope_stop" = USR1 ] && [ "$rc" -eq 138 ]; then requeue "stopped by SIGUSR1 (exit 138)"; fi
    say "failed (exit $rc)"; exit "$rc" ;;
esac
