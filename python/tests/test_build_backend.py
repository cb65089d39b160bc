"""The in-tree build backend (python/_build/scope_build.py): it links MuJoCo from the mujoco
package of the build environment, and says what to do when it cannot. (The whole install from
a fresh clone is scripts/fresh-install-test.sh, run once by CI.)"""

import importlib.util
import os
import shutil
import sys
import types
from pathlib import Path

import pytest

BACKEND = Path(__file__).resolve().parents[1] / "_build" / "scope_build.py"


def load_backend(repo: Path, monkeypatch):
    """The backend as it would run from a checkout at `repo`, over a stand-in maturin."""
    (repo / "python" / "_build").mkdir(parents=True)
    (repo / "Cargo.toml").write_text("[workspace]\n")
    shutil.copy(BACKEND, repo / "python" / "_build" / "scope_build.py")
    calls = []
    fake = types.ModuleType("maturin")
    fake.build_wheel = lambda d, c=None, m=None: calls.append(os.environ.get("MUJOCO_DYNAMIC_LINK_DIR")) or "x.whl"
    fake.get_requires_for_build_wheel = lambda c=None: []
    fake.prepare_metadata_for_build_wheel = lambda d, c=None: "m"
    fake.build_sdist = lambda d, c=None: "x.tar.gz"
    fake.get_requires_for_build_sdist = lambda c=None: []
    monkeypatch.setitem(sys.modules, "maturin", fake)
    spec = importlib.util.spec_from_file_location("scope_build_under_test", repo / "python" / "_build" / "scope_build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod, calls


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the backend links from the wheel on Linux")
def test_the_backend_links_mujoco_from_the_mujoco_package_and_says_why_not(tmp_path, monkeypatch):
    monkeypatch.delenv("MUJOCO_DYNAMIC_LINK_DIR", raising=False)
    mod, calls = load_backend(tmp_path / "repo", monkeypatch)
    # A stand-in mujoco package holding the versioned library.
    pkg = tmp_path / "site" / "mujoco"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / f"libmujoco.so.{mod.MUJOCO}").write_bytes(b"\x7fELF stand-in")
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    monkeypatch.delitem(sys.modules, "mujoco", raising=False)
    assert mod.build_wheel(str(tmp_path / "out")) == "x.whl"
    lib = tmp_path / "repo" / "target" / "mujoco" / "lib"
    assert calls == [str(lib)]
    assert (lib / f"libmujoco.so.{mod.MUJOCO}").read_bytes() == b"\x7fELF stand-in"
    assert os.readlink(lib / "libmujoco.so") == f"libmujoco.so.{mod.MUJOCO}"
    # maturin's other hooks are passed through.
    assert mod.build_sdist(str(tmp_path)) == "x.tar.gz" and mod.get_requires_for_build_wheel() == []
    # A MUJOCO_DYNAMIC_LINK_DIR already set is used as it is.
    monkeypatch.setenv("MUJOCO_DYNAMIC_LINK_DIR", "/opt/mujoco/lib")
    mod.build_wheel(str(tmp_path / "out"))
    assert calls[-1] == "/opt/mujoco/lib"
    monkeypatch.delenv("MUJOCO_DYNAMIC_LINK_DIR")
    # The package without its library, then no package at all: errors that say what to do.
    (pkg / f"libmujoco.so.{mod.MUJOCO}").unlink()
    with pytest.raises(mod.MujocoNotFound, match=r"no libmujoco.so.3.17.0 in the mujoco package .*MUJOCO_DYNAMIC_LINK_DIR"):
        mod.build_wheel(str(tmp_path / "out"))
    monkeypatch.setattr(mod.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(mod.MujocoNotFound, match=r"mujoco package \(3.17.0, a build requirement\) is not installed"):
        mod.build_wheel(str(tmp_path / "out"))
