#!/usr/bin/env bash
# Browser test of `scope replay`: the page is opened in Debian's headless Chromium (driven by
# playwright-core, pinned in tests/browser/package-lock.json; never a downloaded browser) and must
# load with no console error and no network request, draw a non-blank canvas, move the robot when
# the time scrubber moves, and show at the end of the trial the distance that `scope simulate`
# reports as the trial's fitness. Two pages: the Mantis's tripod on flat ground, and the
# quadruped's trot on rough ground (another leg count, and the drawn terrain), and the tripod
# under sim.push (the push arrows).
#
# Self-contained: installs chromium (apt) and playwright-core (npm ci) when missing, builds the
# debug `scope` binary unless SCOPE_BIN names one. Prints one line per check and a final line
# "N passed, M failed"; exits non-zero on any failure.
#
#   scripts/browser-test.sh                  # the test
#   SHOTS=docs/img scripts/browser-test.sh   # also save a screenshot of the replay there
set -uo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

fail_setup() {
  echo "FAIL - setup: $*"
  echo "0 passed, 1 failed"
  exit 1
}

# 1. Chromium from Debian.
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$CHROMIUM" ]; then
  echo "installing chromium (apt)"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null && SUDO=sudo
  { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium; } \
    >/tmp/scope-browser-apt.log 2>&1 || fail_setup "apt-get install chromium failed (see /tmp/scope-browser-apt.log)"
fi
[ -x "$CHROMIUM" ] || fail_setup "no chromium at $CHROMIUM"

# 2. playwright-core, exactly as locked.
command -v node >/dev/null && command -v npm >/dev/null || fail_setup "node and npm are needed"
if [ ! -f tests/browser/node_modules/playwright-core/package.json ] \
  || ! grep -q "\"version\": \"$(node -p "require('./tests/browser/package-lock.json').packages['node_modules/playwright-core'].version")\"" \
    tests/browser/node_modules/playwright-core/package.json; then
  (cd tests/browser && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error) \
    || fail_setup "npm ci in tests/browser failed"
fi

# 3. The scope binary.
if [ -z "${SCOPE_BIN:-}" ]; then
  cargo build -q -p scope --bin scope 2>/tmp/scope-browser-build.log \
    || fail_setup "cargo build -p scope failed (see /tmp/scope-browser-build.log)"
  SCOPE_BIN=$ROOT/target/debug/scope
fi
[ -x "$SCOPE_BIN" ] || fail_setup "no scope binary at $SCOPE_BIN"

# 4. The pages and the simulator's own fitness for the same trials: the Mantis's tripod on flat
# ground (the paper's world), the quadruped's trot on the rough terrain (4 legs, a drawn
# heightfield), and the tripod pushed every 5 s (the drawn push arrows).
TMP=$(mktemp -d "${TMPDIR:-/tmp}/scope-browser-XXXXXX")
trap 'rm -rf "$TMP"' EXIT
# fitness NAME ARGS...: trials[0].distance_m of `scope simulate ARGS --trials 1`.
fitness() {
  local name=$1
  shift
  "$SCOPE_BIN" simulate "$@" --trials 1 >"$TMP/$name-sim.json" 2>"$TMP/$name-sim.err" \
    || fail_setup "scope simulate $* failed: $(tail -n 1 "$TMP/$name-sim.err")"
  node -e '
    const j = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
    const find = (v) => {
      if (v && typeof v === "object") {
        if (!Array.isArray(v) && typeof v.distance_m === "number") return v.distance_m;
        for (const x of Object.values(v)) { const r = find(x); if (r !== undefined) return r; }
      }
      return undefined;
    };
    const d = Array.isArray(j.trials) && j.trials.length ? find(j.trials[0]) : find(j);
    if (d === undefined) process.exit(1);
    console.log(String(d));' "$TMP/$name-sim.json" \
    || fail_setup "no distance_m in the output of scope simulate: $(head -c 300 "$TMP/$name-sim.json")"
}
status=0
for page in "tripod:--gait tripod" "quadruped-rough:--model quadruped --terrain rough --gait trot" \
  "tripod-pushed:--gait tripod --config docs/robustness/check-push.toml"; do
  name=${page%%:*}
  # shellcheck disable=SC2206
  args=(${page#*:})
  "$SCOPE_BIN" replay "${args[@]}" --trials 1 --out "$TMP/$name.html" \
    2>"$TMP/$name-replay.err" || fail_setup "scope replay ${args[*]} failed: $(tail -n 1 "$TMP/$name-replay.err")"
  EXPECTED=$(fitness "$name" "${args[@]}") || { echo "$EXPECTED"; exit 1; }
  echo "== $name: scope simulate ${args[*]}: fitness of trial 0 = $EXPECTED m"
  # 5. The browser checks (the tripod's screenshot is the README's docs/img/replay.png).
  shots=()
  if [ -n "${SHOTS:-}" ]; then
    dir=$SHOTS
    [ "$name" = tripod ] || dir=$SHOTS/replay-$name
    mkdir -p "$dir" && shots=("$dir")
  fi
  CHROMIUM=$CHROMIUM node tests/browser/replay.test.mjs "$TMP/$name.html" "$EXPECTED" "${shots[@]}" \
    || status=1
done
exit $status
