#!/usr/bin/env bash
# The Python package's tests (python/tests), as `make test` and CI run them: builds the wheel
# with `pip install ./python[test]` into a venv of its own (target/pyvenv, created once), then
# runs pytest against the CLI that `cargo test` built (target/debug/scope).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/target/pyvenv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >&2
# The dependencies once; the package itself every time (it is this checkout's code).
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$root/python[test]" >&2
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps --force-reinstall "$root/python" >&2
[ -x "$root/target/debug/scope" ] || cargo build -p scope >&2
cd "$root"
SCOPE_BIN="$root/target/debug/scope" "$venv/bin/python" -m pytest -q python/tests
