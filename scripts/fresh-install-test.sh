#!/usr/bin/env bash
# The README's Python install from a fresh clone: `git clone` of this checkout's HEAD, a clean
# venv (no system site-packages), `pip install ./python` alone (no `make mujoco`, no
# MUJOCO_DYNAMIC_LINK_DIR, no target/ folder), then `import scope` from another folder and one
# short trial. This builds the extension from scratch in the clone (several minutes), so CI
# runs it once (.ci/run), not in `make test`. Prints how long the install took.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/scope-fresh.XXXXXX")
trap 'rm -rf "$work"' EXIT
# Nothing of this checkout's build may leak in.
unset MUJOCO_DYNAMIC_LINK_DIR MUJOCO_STATIC_LINK_DIR CARGO_TARGET_DIR LD_LIBRARY_PATH PYTHONPATH VIRTUAL_ENV
git clone --quiet --no-hardlinks "$root" "$work/scope"
[ ! -e "$work/scope/target" ] || { echo "fresh-install: the clone has a target/ folder" >&2; exit 1; }
python3 -m venv "$work/venv"
start=$(date +%s)
"$work/venv/bin/python" -m pip install --quiet --disable-pip-version-check "$work/scope/python"
echo "fresh-install: pip install ./python took $(( $(date +%s) - start )) s" >&2
mkdir "$work/elsewhere"
cd "$work/elsewhere"
"$work/venv/bin/python" - <<'PY'
import numpy as np
import scope

cfg = scope.Config.preset("paper").with_overrides({"sim": {"mode": "reset", "trial_steps": 100}})
g = np.random.default_rng(1).uniform(-1, 1, size=(1, cfg.genome_len)).repeat(2, axis=0)
f = scope.Evaluator(cfg, jobs=1).evaluate(g)
assert f.shape == (2,) and np.isfinite(f).all() and f[0] == f[1] and f[0] > 0, f
# The extension uses the library of the installed mujoco package, not one of the build's.
import mujoco, pathlib
maps = pathlib.Path("/proc/self/maps").read_text()
libs = {l.split()[-1] for l in maps.splitlines() if "libmujoco" in l}
assert libs and all(pathlib.Path(mujoco.__file__).parent.as_posix() in l for l in libs), libs
print(f"fresh-install: scope {scope.__version__} imported from {scope.__file__}, a trial ran ({f[0]:.4f} m)")
PY
