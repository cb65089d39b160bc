#!/usr/bin/env bash
# End-to-end speed of `scope evaluate` (docs/robustness.md, "Cost"): one genome on
# suites/robustness.toml (46 trials: 6 random conditions x 5 trials + 16 deterministic), at
# --jobs 1 and --jobs 2, against `scope simulate` running the same number of reset-mode trials
# of the same genome in one process (the bare control loop), all in the same run.
#   scripts/bench_evaluate.sh [GENOME] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
genome=${1:-docs/results/default-physics/best-scope.json}
repeats=${2:-5}
bin=target/release/scope
[ -x "$bin" ] || cargo build --release -p scope >&2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }
best() { sort -g | head -1; }
run_eval() {
  for _ in $(seq "$repeats"); do
    t0=$(now)
    "$bin" evaluate --genome "$genome" --suite robustness --jobs "$1" --out "$tmp/e$1" --force >/dev/null 2>&1
    python3 -c "print($(now) - $t0)"
  done | best
}
run_sim() {
  for _ in $(seq "$repeats"); do
    t0=$(now)
    "$bin" simulate --genome "$genome" --mode reset --trials 46 >/dev/null 2>&1
    python3 -c "print($(now) - $t0)"
  done | best
}
j1=$(run_eval 1)
j2=$(run_eval 2)
sim=$(run_sim)
printf '{"trials": 46, "repeats": %s, "best_of_wall_s": {"evaluate_jobs1": %.3f, "evaluate_jobs2": %.3f, "simulate_one_process": %.3f}, "speedup_jobs2": %.3f, "evaluate_jobs1_vs_simulate": %.3f}\n' \
  "$repeats" "$j1" "$j2" "$sim" "$(python3 -c "print($j1 / $j2)")" "$(python3 -c "print($j1 / $sim)")"
