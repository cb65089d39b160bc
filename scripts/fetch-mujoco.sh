#!/usr/bin/env bash
# Puts libmujoco.so into target/mujoco/lib, where .cargo/config.toml points mujoco-rs at build
# time and the build scripts point the binaries' rpath at run time. Idempotent and quiet when
# the library is already there.
#
# The MuJoCo version is pinned in one place: the mujoco-rs version in Cargo.lock
# ("7.0.0+mj-3.17.0" -> 3.17.0). The library comes from the matching PyPI wheel, which ships
# the same shared object as the upstream release.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
ver=$(grep -A1 '^name = "mujoco-rs"$' "$root/Cargo.lock" | sed -n 's/^version = ".*+mj-\([0-9.]*\)"$/\1/p')
if [ -z "$ver" ]; then
  echo "fetch-mujoco: cannot read the MuJoCo version of mujoco-rs from Cargo.lock" >&2
  exit 1
fi
lib="$root/target/mujoco/lib"
if [ -f "$lib/libmujoco.so.$ver" ] && [ -e "$lib/libmujoco.so" ]; then
  exit 0
fi
command -v python3 >/dev/null || { echo "fetch-mujoco: python3 with pip is needed to fetch MuJoCo $ver from PyPI" >&2; exit 1; }
wheels="$root/target/mujoco/wheel"
mkdir -p "$wheels" "$lib"
echo "fetch-mujoco: fetching the mujoco==$ver wheel from PyPI for libmujoco.so.$ver" >&2
if ! python3 -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
     -d "$wheels" "mujoco==$ver" >&2; then
  echo "fetch-mujoco: pip could not download mujoco==$ver; check access to PyPI, or put libmujoco.so.$ver into $lib by hand" >&2
  exit 1
fi
python3 - "$wheels" "$lib" "$ver" <<'PY'
import glob, os, sys, zipfile
wheels, lib, ver = sys.argv[1:]
name = f"libmujoco.so.{ver}"
for whl in sorted(glob.glob(os.path.join(wheels, f"mujoco-{ver}-*.whl"))):
    with zipfile.ZipFile(whl) as z:
        member = next((m for m in z.namelist() if m.endswith("/" + name)), None)
        if member is None:
            continue
        tmp = os.path.join(lib, name + ".tmp")
        with z.open(member) as src, open(tmp, "wb") as dst:
            dst.write(src.read())
        os.chmod(tmp, 0o755)
        os.replace(tmp, os.path.join(lib, name))
        break
else:
    sys.exit(f"fetch-mujoco: no {name} inside the downloaded wheel")
PY
ln -sf "libmujoco.so.$ver" "$lib/libmujoco.so"
echo "fetch-mujoco: MuJoCo $ver ready in $lib" >&2
