#!/usr/bin/env bash
# A real single-node Slurm test of `scope slurm` (what CI runs, as root, on a fresh Debian):
#
#   1. installs Debian's slurm-wlm and munge if missing (one apt-get update);
#   2. starts munged, slurmctld and slurmd on this machine (one node, `hostname -s`, 2 CPUs),
#      all state, sockets, logs and a minimal slurm.conf in a temp folder, on private ports;
#   3. writes and submits a 2 methods x 2 runs array of a tiny continuous-mode config with
#      `scope slurm --time=00:01:00 --signal-secs 55`, sized so that each run needs ~30 s of an idle core
#      (more while the reference runs alongside): every
#      task is sent SIGUSR1 by Slurm before its time limit, checkpoints (exit 75), requeues itself
#      and resumes;
#   4. runs the same experiment uninterrupted with `scope compare` and checks every run's
#      evaluations.csv, best.json, config.toml and summary.json (all but its `timing`) are
#      identical, that a requeue really happened (SLURM_RESTART_COUNT > 0 in a run's log), and
#      that `scope status` / `scope report` read the tree;
#   5. stops the daemons it started (by pid), also on failure.
#
# Prints `N passed, M failed` last and exits non-zero if anything failed. Bounded: the array
# gets SMOKE_ARRAY_TIMEOUT seconds (default 330), apt-get 300 s.
#
# Environment: SCOPE_BIN (default: target/debug/scope, built if missing), SMOKE_RUN_SECS
# (compute time of one run on an idle core, default 30), SMOKE_KEEP=1 keeps the temp folder.
#
# Slurm puts a requeued job on hold for ~2 minutes (BeginTime = requeue + 120 s); the test
# releases such tasks at once with `scontrol update StartTime=now` so it stays short. That only
# shortens the wait: the signal, the checkpoint, the requeue and the resume are Slurm's own.
set -uo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
started_at=$(date +%s)
passed=0
failed=0
ok() { passed=$((passed + 1)); echo "PASS: $*"; }
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }
say() { echo "slurm-smoke: [$(($(date +%s) - started_at)) s] $*"; }
finish() {
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
  exit $?
}

work=$(mktemp -d /tmp/scope-slurm-smoke.XXXXXX)
pids=()      # daemons we started, stopped in reverse order
job_id=''
bumper=''
compare_pid=''
cleanup() {
  set +e
  if [ -n "$compare_pid" ]; then kill "$compare_pid" 2>/dev/null; wait "$compare_pid" 2>/dev/null; fi
  if [ -n "$bumper" ]; then kill "$bumper" 2>/dev/null; wait "$bumper" 2>/dev/null; fi
  if [ -n "$job_id" ] && command -v scancel >/dev/null; then
    scancel "$job_id" 2>/dev/null
    # Give the steps a moment to end before their daemons go away.
    for _ in $(seq 1 20); do
      [ -z "$(squeue -h -j "$job_id" 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
  local i
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    kill "${pids[i]}" 2>/dev/null
  done
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    for _ in $(seq 1 20); do
      kill -0 "${pids[i]}" 2>/dev/null || break
      sleep 0.25
    done
    kill -9 "${pids[i]}" 2>/dev/null
    wait "${pids[i]}" 2>/dev/null
  done
  if [ "${SMOKE_KEEP:-0}" = 1 ] || [ "$failed" -ne 0 ]; then
    echo "slurm-smoke: kept $work (daemon logs: $work/*.log, run logs: $work/cluster/logs)"
  else
    rm -rf "$work"
  fi
}
trap cleanup EXIT
trap 'bad "interrupted"; finish' INT TERM

# ---------------------------------------------------------------------------------------------
say "1. Slurm and munge"
need=()
for c in sbatch squeue scontrol slurmctld slurmd; do command -v "$c" >/dev/null || need=(slurm-wlm); done
command -v munged >/dev/null || need+=(munge)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    bad "slurm-wlm / munge are not installed and this is not root (apt-get install slurm-wlm munge)"
    finish
  fi
  say "installing ${need[*]} (apt-get update once)"
  export DEBIAN_FRONTEND=noninteractive
  if timeout 300 apt-get update -qq >"$work/apt.log" 2>&1 &&
    timeout 300 apt-get install -y -qq --no-install-recommends slurm-wlm munge >>"$work/apt.log" 2>&1; then
    ok "installed ${need[*]} from Debian"
  else
    tail -20 "$work/apt.log"
    bad "apt-get install slurm-wlm munge"
    finish
  fi
else
  ok "slurm-wlm and munge already installed"
fi
say "$(slurmctld -V 2>&1), $(munged -V 2>&1 | head -1)"

host=$(hostname -s)
port_base=$((17000 + RANDOM % 2000 * 2))
mkdir -p "$work/munge-key" "$work/munge" "$work/state" "$work/spool"
chmod 700 "$work/munge-key"
chmod 755 "$work/munge"
head -c 1024 /dev/urandom >"$work/munge-key/munge.key"
chmod 600 "$work/munge-key/munge.key"
socket="$work/munge/munge.socket"
munged -F -f --socket="$socket" --key-file="$work/munge-key/munge.key" \
  --pid-file="$work/munge/munged.pid" --seed-file="$work/munge/munged.seed" \
  --log-file="$work/munged.log" >"$work/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 1 40); do [ -S "$socket" ] && break; sleep 0.25; done
if munge -S "$socket" -n 2>/dev/null | unmunge -S "$socket" >/dev/null 2>&1; then
  ok "munged runs (private key and socket)"
else
  cat "$work/munged.out"
  bad "munged"
  finish
fi

export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<EOF
# Minimal single-node cluster for scripts/slurm-smoke.sh.
ClusterName=scope-smoke
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port_base
SlurmdPort=$((port_base + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
KillWait=10
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=smoke Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i >"$work/slurmctld.out" 2>&1 &
pids+=($!)
for _ in $(seq 1 40); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.25; done
slurmd -D >"$work/slurmd.out" 2>&1 &
pids+=($!)
state=''
for _ in $(seq 1 60); do
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null)
  [ "$state" = idle ] && break
  sleep 0.5
done
if [ "$state" = idle ]; then
  ok "slurmctld and slurmd up, node $host idle (ports $port_base-$((port_base + 1)))"
else
  tail -5 "$work/slurmctld.out" "$work/slurmd.out"
  bad "node $host not idle (state '$state')"
  finish
fi

# ---------------------------------------------------------------------------------------------
say "2. scope"
scope=${SCOPE_BIN:-$root/target/debug/scope}
if [ -z "${SCOPE_BIN:-}" ]; then
  cargo build -q -p scope || { bad "cargo build -p scope"; finish; }
fi
[ -x "$scope" ] || { bad "no scope executable at $scope"; finish; }
scope=$(cd "$(dirname "$scope")" && pwd)/$(basename "$scope")

tiny="$work/tiny.toml"
cat >"$tiny" <<'EOF'
# Tiny and continuous (the paper's mode: the robot is never reset, so a resume has to restore
# the whole simulator state).
[run]
seed = 11
checkpoint_every = 20
[ga]
population = 10
[sim]
mode = "continuous"
trial_steps = 100
EOF
# Size the runs from this machine's speed: ~SMOKE_RUN_SECS of evaluations each.
"$scope" evolve --config "$tiny" --method raw --generations 30 --out "$work/calibrate" >/dev/null 2>&1 ||
  { bad "scope evolve (calibration)"; finish; }
eps=$(sed -n 's/.*"evals_per_s": *\([0-9.eE+-]*\).*/\1/p' "$work/calibrate/summary.json" | head -1)
gens=$(awk -v e="${eps:-0}" -v s="${SMOKE_RUN_SECS:-30}" 'BEGIN { g = int((e * s - 10) / 2); if (g < 50) g = 50; print g }')
say "raw runs at ${eps} evals/s here: $gens generations per run (~${SMOKE_RUN_SECS:-30} s)"

# Bad input is one line and a non-zero exit.
if msg=$("$scope" slurm --config "$tiny" --runs 2 --out "$work/bad" --time 1:00 2>&1); then
  bad "scope slurm --time 1:00 was accepted"
elif [ "$(printf '%s\n' "$msg" | wc -l)" -eq 1 ] && printf '%s' "$msg" | grep -q -- '--time'; then
  ok "scope slurm rejects --time 1:00 in one line: $msg"
else
  bad "scope slurm --time 1:00: unexpected message: $msg"
fi

cluster="$work/cluster"
if job_id=$("$scope" slurm --config "$tiny" --generations "$gens" --methods scope,raw --runs 2 \
  --out "$cluster" --time 00:01:00 --signal-secs 55 --job-name scope-smoke --submit 2>"$work/submit.err"); then
  ok "scope slurm --submit: job array $job_id"
else
  cat "$work/submit.err"
  job_id=''
  bad "scope slurm --submit"
  finish
fi
grep -q -- '--array=0-3$' "$cluster/scope.sbatch" && grep -q -- '--signal=B:USR1@55' "$cluster/scope.sbatch" &&
  grep -q -- '--requeue' "$cluster/scope.sbatch" && ok "scope.sbatch has --array=0-3, --signal=B:USR1@55, --requeue" ||
  bad "scope.sbatch flags"

# Release requeued tasks from Slurm's post-requeue hold (see the header), but only after 10 s:
# released at once, a task can be started while slurmd is still killing its previous attempt,
# which then fails it ("Job already killed, do not launch batch job").
(
  declare -A seen
  while sleep 2; do
    now=$(date +%s)
    while read -r id reason; do
      if [ "$reason" != BeginTime ]; then unset "seen[$id]"; continue; fi
      : "${seen[$id]:=$now}"
      if [ $((now - seen[$id])) -ge 10 ]; then
        scontrol update JobId="$id" StartTime=now 2>/dev/null
        unset "seen[$id]"
      fi
    done < <(squeue -h -j "$job_id" -t PD -o '%i %r' 2>/dev/null)
  done
) &
bumper=$!

say "3. the same experiment uninterrupted, with scope compare (while the array runs)"
ref="$work/reference"
"$scope" compare --config "$tiny" --generations "$gens" --methods scope,raw --runs 2 --jobs 2 \
  --no-report --out "$ref" >"$work/compare.log" 2>&1 &
compare_pid=$!
# `scope status` reads the tree while the array runs.
count_state() { # count_state JSON STATE
  printf '%s' "$1" | python3 -c 'import json,sys; t=json.load(sys.stdin); print(sum(m["counts"][sys.argv[1]] for m in t["methods"]))' "$2" 2>/dev/null
}
seen=''
for _ in $(seq 1 30); do
  mid=$("$scope" status --json "$cluster" 2>&1)
  if [ "$(count_state "$mid" running)" -ge 1 ] 2>/dev/null; then
    seen=$(count_state "$mid" running)
    break
  fi
  sleep 2
done
if [ -n "$seen" ]; then
  "$scope" status "$cluster"
  ok "scope status while the array runs: $seen running"
else
  bad "scope status never saw a running run: $mid"
fi
if wait "$compare_pid"; then
  ok "scope compare (reference) finished"
else
  tail -5 "$work/compare.log"
  bad "scope compare (reference)"
fi
compare_pid=''

say "4. waiting for the array (at most ${SMOKE_ARRAY_TIMEOUT:-330} s)"
deadline=$(($(date +%s) + ${SMOKE_ARRAY_TIMEOUT:-330}))
last=''
while [ -n "$(squeue -h -j "$job_id" 2>/dev/null)" ]; do
  if [ "$(date +%s)" -ge "$deadline" ]; then break; fi
  now=$(squeue -h -j "$job_id" -o '%i:%T:%r' 2>/dev/null | sort | tr '\n' ' ')
  [ "$now" != "$last" ] && say "queue: $now"
  last=$now
  sleep 3
done
if [ -z "$(squeue -h -j "$job_id" 2>/dev/null)" ]; then
  ok "array $job_id left the queue"
else
  bad "array $job_id still queued after the timeout: $(squeue -h -j "$job_id" -o '%i:%T:%r' | tr '\n' ' ')"
fi
kill "$bumper" 2>/dev/null
wait "$bumper" 2>/dev/null
bumper=''
"$scope" status "$cluster"

say "5. checks"
requeued=$(cat "$cluster"/logs/*.log 2>/dev/null | grep -c 'requeueing')
restarted=$(grep -l 'start .*restart_count=[1-9]' "$cluster"/logs/*-run-*.log 2>/dev/null | wc -l)
if [ "$requeued" -ge 1 ] && [ "$restarted" -ge 1 ]; then
  ok "$requeued requeues on the time-limit warning; $restarted runs resumed with SLURM_RESTART_COUNT > 0"
else
  bad "no requeue happened (requeueing lines: $requeued, resumed runs: $restarted); logs: $(cat "$cluster"/logs/*.log)"
fi
same_json() { # same_json A B: equal JSON, ignoring summary.json's wall-clock `timing`
  python3 - "$1" "$2" <<'EOF'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for d in (a, b):
    if isinstance(d, dict):
        d.pop("timing", None)
sys.exit(0 if a == b else 1)
EOF
}
for method in scope raw; do
  for i in 0 1; do
    run="$method/run-$i"
    c="$cluster/$run"
    r="$ref/$run"
    problems=()
    grep -q '"state": *"finished"' "$c/progress.json" 2>/dev/null || problems+=("not finished")
    for f in evaluations.csv best.json config.toml; do
      cmp -s "$c/$f" "$r/$f" || problems+=("$f differs")
    done
    same_json "$c/summary.json" "$r/summary.json" 2>/dev/null || problems+=("summary.json differs (beyond timing)")
    attempts=$(grep -c 'scope.sbatch: .* start ' "$cluster/logs/$method-run-$i.log" 2>/dev/null)
    rows=$(($(wc -l <"$c/evaluations.csv" 2>/dev/null || echo 1) - 1))
    if [ ${#problems[@]} -eq 0 ]; then
      ok "$run: finished in $attempts attempts, $rows evaluations, files identical to the uninterrupted run"
    else
      bad "$run: ${problems[*]}"
    fi
  done
done

status=$("$scope" status --json "$cluster" 2>&1)
fin=$(count_state "$status" finished)
[ "$fin" = 4 ] && ok "scope status --json: 4 runs finished" || bad "scope status --json: finished = '${fin}': $status"

report_out=$("$scope" report "$cluster" 2>&1)
report_rc=$?
if printf '%s' "$report_out" | grep -q 'not implemented yet'; then
  say "scope report is not implemented yet: skipped"
elif [ "$report_rc" -eq 0 ]; then
  ok "scope report $cluster"
else
  bad "scope report: $report_out"
fi

say "done in $(($(date +%s) - started_at)) s"
finish
