#!/usr/bin/env bash
# The Python package's tests (python/tests), as `make test` and CI run them: builds the wheel
# once with `pip wheel ./python`, installs it with its test extras into a venv of its own
# (target/pyvenv, created once), then runs pytest against the CLI that `cargo test` built
# (target/debug/scope). Arguments go to pytest (`bash scripts/python-tests.sh -k load_runs`).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/target/pyvenv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >&2
# The wheel is built once (it is this checkout's code), then installed with its test extras; the
# dependencies are fetched only the first time.
wheels="$root/target/wheels/pytest"
rm -rf "$wheels"
"$venv/bin/python" -m pip wheel --quiet --disable-pip-version-check --no-deps -w "$wheels" "$root/python" >&2
wheel=$(ls "$wheels"/*.whl)
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$wheel[test]" >&2
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps --force-reinstall "$wheel" >&2
[ -x "$root/target/debug/scope" ] || cargo build -p scope >&2
cd "$root"
SCOPE_BIN="$root/target/debug/scope" "$venv/bin/python" -m pytest -q python/tests "$@"
