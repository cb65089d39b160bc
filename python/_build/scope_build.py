"""The PEP 517 build backend of the scope package: maturin's, after putting MuJoCo's library
where the Rust build links to it.

`pip install ./python` must work from a fresh clone with nothing but Rust and Python: no
`make mujoco`, no system packages. The Rust side (mujoco-rs) links against `libmujoco.so` in
the folder `MUJOCO_DYNAMIC_LINK_DIR` names; the library is the one the pinned `mujoco` PyPI
package ships, which is a build requirement (python/pyproject.toml), so it is already in the
build environment. Before maturin builds, this backend copies it into `target/mujoco/lib` (the
folder `.cargo/config.toml` and `scripts/fetch-mujoco.sh` use, so a later `cargo build` finds
it too; a stable path, so cargo does not rebuild mujoco-rs each time) and sets
`MUJOCO_DYNAMIC_LINK_DIR` to it. At run time the extension finds the same library in the
installed `mujoco` package (its run path is `$ORIGIN/../mujoco`, crates/scope-py/build.rs).

A `MUJOCO_DYNAMIC_LINK_DIR` already set is used as it is.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import sys
from pathlib import Path

import maturin as _maturin

#: The MuJoCo of mujoco-rs in Cargo.lock (7.0.0+mj-3.17.0), and of the `mujoco` requirement.
MUJOCO = "3.17.0"


class MujocoNotFound(RuntimeError):
    pass


def _library_in(package: Path) -> Path:
    """The versioned MuJoCo library inside the `mujoco` package folder."""
    name = f"libmujoco.so.{MUJOCO}" if sys.platform.startswith("linux") else None
    if name is None:
        raise MujocoNotFound(
            f"scope's build: linking MuJoCo from the mujoco wheel is done on Linux only (this is "
            f"{sys.platform}); set MUJOCO_DYNAMIC_LINK_DIR to the lib/ folder of MuJoCo {MUJOCO}"
        )
    lib = package / name
    if not lib.is_file():
        raise MujocoNotFound(
            f"scope's build: no {name} in the mujoco package at {package} (the build requirement "
            f"mujoco=={MUJOCO}); reinstall it, or set MUJOCO_DYNAMIC_LINK_DIR to a folder holding "
            f"libmujoco.so of MuJoCo {MUJOCO}"
        )
    return lib


def _link_dir() -> Path:
    """Where the build links MuJoCo from (`<repository>/target/mujoco/lib`), filled from the
    `mujoco` package of the build environment."""
    spec = importlib.util.find_spec("mujoco")
    if spec is None or not spec.submodule_search_locations:
        raise MujocoNotFound(
            f"scope's build: the mujoco package ({MUJOCO}, a build requirement) is not installed in "
            f"the build environment; build with pip's build isolation (the default), or pip install "
            f"mujoco=={MUJOCO} first, or set MUJOCO_DYNAMIC_LINK_DIR to a folder holding "
            f"libmujoco.so of MuJoCo {MUJOCO}"
        )
    lib = _library_in(Path(next(iter(spec.submodule_search_locations))))
    here = Path(__file__).resolve().parent  # python/_build
    root = here.parent.parent
    if not (root / "Cargo.toml").is_file():  # not a checkout (an unpacked sdist): beside it
        root = here.parent
    dest = root / "target" / "mujoco" / "lib"
    dest.mkdir(parents=True, exist_ok=True)
    target = dest / lib.name
    if not target.is_file() or target.stat().st_size != lib.stat().st_size:
        tmp = dest / (lib.name + ".tmp")
        shutil.copyfile(lib, tmp)
        os.chmod(tmp, 0o755)
        os.replace(tmp, target)
    link = dest / "libmujoco.so"
    if not link.exists():
        if link.is_symlink():  # dangling
            link.unlink()
        link.symlink_to(lib.name)
    return dest


def _prepare() -> None:
    if os.environ.get("MUJOCO_DYNAMIC_LINK_DIR"):
        return
    d = _link_dir()
    print(f"scope's build: linking MuJoCo {MUJOCO} from {d} (copied from the mujoco wheel)", file=sys.stderr)
    os.environ["MUJOCO_DYNAMIC_LINK_DIR"] = str(d)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    _prepare()
    return _maturin.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _prepare()
    return _maturin.build_editable(wheel_directory, config_settings, metadata_directory)


# The rest is maturin's, as it is (the hooks this maturin has).
for _hook in (
    "get_requires_for_build_wheel",
    "get_requires_for_build_editable",
    "prepare_metadata_for_build_wheel",
    "prepare_metadata_for_build_editable",
    "build_sdist",
    "get_requires_for_build_sdist",
):
    if hasattr(_maturin, _hook):
        globals()[_hook] = getattr(_maturin, _hook)
