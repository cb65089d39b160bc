#!/usr/bin/env bash
# End-to-end speed of a gait map (docs/optimisers.md, "Gait maps"): `scope evolve` with
# MAP-Elites (batches of 100 on --jobs 2) against `scope evolve` with the SSGA (one trial at a
# time, in order), both in reset mode with Cully et al.'s 5 s trials (157 control steps), the
# same number of evaluations, in the same run. Prints evaluations per wall second and the ratio.
#   scripts/bench_map.sh [EVALUATIONS] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
evals=${1:-1000}
repeats=${2:-3}
bin=target/release/scope
[ -x "$bin" ] || cargo build --release -p scope >&2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/common.toml" <<TOML
[run]
evaluations = $evals
checkpoint_every = 1000000
[sim]
mode = "reset"
trial_steps = 157
TOML
cat > "$tmp/map.toml" <<TOML
[optimizer]
algorithm = "map-elites"
[qd]
batch = 100
initial = 100
TOML
now() { date +%s.%N; }
best() { sort -g | head -1; }
time_run() {
  for r in $(seq "$repeats"); do
    t0=$(now)
    "$bin" evolve --config "$tmp/common.toml" "$@" --seed 1 --out "$tmp/run-$r" --force >/dev/null 2>&1
    python3 -c "print($(now) - $t0)"
  done | best
}
ssga=$(time_run)
map1=$(time_run --config "$tmp/map.toml" --jobs 1)
map2=$(time_run --config "$tmp/map.toml" --jobs 2)
printf '{"evaluations": %s, "repeats": %s, "best_of_wall_s": {"ssga": %.3f, "map_jobs1": %.3f, "map_jobs2": %.3f}, "evals_per_s": {"ssga": %.1f, "map_jobs1": %.1f, "map_jobs2": %.1f}, "map_jobs2_over_ssga": %.3f}\n' \
  "$evals" "$repeats" "$ssga" "$map1" "$map2" \
  "$(python3 -c "print($evals / $ssga)")" "$(python3 -c "print($evals / $map1)")" "$(python3 -c "print($evals / $map2)")" \
  "$(python3 -c "print($ssga / $map2)")"
