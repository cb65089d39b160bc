#!/usr/bin/env bash
# The gait-map study's recovery part (docs/qd.md, M2): `scope adapt` on every finished map of a
# tree, for each of Cully et al.'s damage conditions (each leg missing, RM shortened to half, RM
# and LM missing), J at a time (each adapt is one process: its ITE and random trials are quick,
# its from-scratch SSGA run is one thread). Resumable: a condition whose adapt.json exists is
# skipped.
#   scripts/qd_adapt_study.sh TREE OUT [J]
# MAX_TRIALS (default 20) and SCRATCH_FACTOR (default 100) change the budget (smoke tests).
set -euo pipefail
tree=$1; out=$2; jobs=${3:-2}
bin=${SCOPE_BIN:-target/release/scope}
max_trials=${MAX_TRIALS:-20}; scratch=${SCRATCH_FACTOR:-100}
conditions=(
  "rp-missing:RP=missing" "rm-missing:RM=missing" "ra-missing:RA=missing"
  "lp-missing:LP=missing" "lm-missing:LM=missing" "la-missing:LA=missing"
  "rm-shortened:RM=shortened:0.5" "rm-lm-missing:RM=missing,LM=missing"
)
todo=()
for map in "$tree"/*/run-*/; do
  [ -f "$map/archive.json" ] || { echo "skip $map: no archive.json (unfinished?)" >&2; continue; }
  arm=$(basename "$(dirname "$map")"); run=$(basename "$map")
  seed=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['seed'])" "$map/summary.json")
  for c in "${conditions[@]}"; do
    name=${c%%:*}; damage=${c#*:}
    dir="$out/$arm/$run/$name"
    [ -f "$dir/adapt.json" ] && continue
    args=""
    IFS=',' read -ra legs <<< "$damage"
    for d in "${legs[@]}"; do args="$args --damage $d"; done
    todo+=("$bin adapt --archive $map $args --max-trials $max_trials --scratch-factor $scratch --seed $seed --jobs 1 --out $dir")
  done
done
echo "${#todo[@]} adaptations to run, $jobs at a time" >&2
printf '%s\n' "${todo[@]}" | xargs -P "$jobs" -I{} sh -c '{} > /dev/null 2>&1 || echo "failed: {}" >&2'
echo "done" >&2
