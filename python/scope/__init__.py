"""scope from Python: the SCOPE study's hexapod, its compression and its run data.

A thin layer over scope's Rust engine (the same code as the ``scope`` command line)::

    import numpy as np, scope
    cfg = scope.Config.preset("paper")                  # or scope.Config.from_toml("my.toml")
    cfg = cfg.with_overrides({"run": {"method": "raw"}, "sim": {"mode": "reset"}})
    z = scope.compress(x, 6, 9)                         # (N, M) float64 -> (54,) DCT block
    ev = scope.Evaluator(cfg, jobs=2, seed=1)           # simulators on Rust threads
    f = ev.evaluate(genomes)                            # (B, genome_len) -> (B,) distances, m
    t = scope.load_runs("runs/quick")                   # pyarrow.Table, as `scope export`
    scope.evolve(cfg, out="runs/x")                     # the CLI's run loop

MuJoCo comes from the ``mujoco`` PyPI package of the version the Rust side is built
against; importing scope imports it first, so the extension uses its library.
"""

from __future__ import annotations

import json as _json
from pathlib import Path as _Path
from typing import TYPE_CHECKING, Any, Callable, Dict, Literal, Mapping, Optional, Union, overload

if TYPE_CHECKING:  # pragma: no cover - for type checkers only
    import numpy.typing as _npt

_MUJOCO = "3.17.0"

try:
    import mujoco as _mujoco
except ImportError as _e:  # pragma: no cover - exercised by users without mujoco
    raise ImportError(
        f"scope needs the mujoco package, version {_MUJOCO} (pip install mujoco=={_MUJOCO}): {_e}"
    ) from _e
if getattr(_mujoco, "__version__", None) != _MUJOCO:
    raise ImportError(
        f"scope was built against MuJoCo {_MUJOCO} but mujoco {getattr(_mujoco, '__version__', '?')} "
        f"is installed: pip install mujoco=={_MUJOCO}"
    )

import importlib.util as _ilu  # noqa: E402

if _ilu.find_spec(__name__ + "._scope") is None:
    # Python imports ./scope first when run from inside python/ (the repository's source
    # folder, which has no compiled extension): without this, `from . import _scope` fails as a
    # "partially initialized module (most likely due to a circular import)".
    _here = _Path(__file__).resolve().parent
    _source = (_here.parent / "pyproject.toml").is_file()
    raise ImportError(
        f"scope: no compiled extension (scope._scope) in {_here}"
        + (
            ": this is the repository's source folder, which Python imports first when run from "
            "inside python/. Run Python from another folder to use the installed package "
            "(pip install ./python)."
            if _source
            else ": reinstall the package (pip install ./python)."
        )
    )

from . import _args, _scope  # noqa: E402
from ._runs import load_runs  # noqa: E402

__version__: str = _scope.__version__

if _scope.mujoco_version() != _MUJOCO:  # pragma: no cover - a build/packaging mismatch
    raise ImportError(
        f"the scope extension was built against MuJoCo {_scope.mujoco_version()}, "
        f"this package expects {_MUJOCO}"
    )

import numpy as _np  # noqa: E402

__all__ = ["Config", "compress", "Evaluator", "Simulator", "load_runs", "load_genome", "evolve"]


class Config:
    """A resolved, validated configuration (what ``scope config show`` prints).

    Build one with :meth:`preset` or :meth:`from_toml`; every change goes through
    :meth:`with_overrides`, which returns a new, validated config. A bad value raises
    ``ValueError`` naming the field, its value and what is allowed.
    """

    __slots__ = ("_c",)

    def __init__(self, _inner: "_scope.Config"):
        self._c = _inner

    @staticmethod
    def preset(name: str) -> "Config":
        """A built-in preset: ``paper``, ``quick``, ``physics-16ms`` or ``release``."""
        return Config(_scope.Config.preset(name))

    @staticmethod
    def from_toml(path: Union[str, _Path]) -> "Config":
        """A TOML config file, over the defaults (as ``scope evolve --config``)."""
        return Config(_scope.Config.from_toml(str(path)))

    @staticmethod
    def from_toml_str(text: str) -> "Config":
        """A config from TOML text."""
        return Config(_scope.Config.from_toml_str(text))

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Config":
        """This config with ``overrides`` merged in, table by table, e.g.
        ``{"run": {"method": "raw"}, "sim": {"mode": "reset"}}``; validated."""
        if not isinstance(overrides, Mapping):
            raise TypeError(f"overrides: a dict of config tables, not {type(overrides).__name__}")
        text = _json.dumps(_args.plain(overrides, ""), allow_nan=False)
        return Config(self._c.with_overrides_json(text))

    @property
    def genome_len(self) -> int:
        """Genes of the policy (108 for SCOPE's 6x9 block: 54 weights and 54 biases)."""
        return self._c.genome_len

    @property
    def active_genes(self) -> int:
        """Genes that can change the gait (fewer than ``genome_len`` for raw ``first54``)."""
        return self._c.active_genes

    @property
    def inputs(self) -> int:
        """Policy inputs per control cycle (54 for SCOPE's 6x9 block)."""
        return self._c.inputs

    @property
    def method(self) -> str:
        """The input kind: ``scope``, ``raw``, ``open-loop``, ..."""
        return self._c.method

    @property
    def mode(self) -> str:
        """``continuous`` (the paper's: the robot is never reset) or ``reset``."""
        return self._c.mode

    @property
    def seed(self) -> int:
        """The run seed."""
        return self._c.seed

    def to_toml(self) -> str:
        """The whole config as TOML (readable by :meth:`from_toml`)."""
        return self._c.to_toml()

    def hash(self) -> str:
        """``sha256:`` of the config, as run folders record it."""
        return self._c.hash()

    def __repr__(self) -> str:
        return repr(self._c)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Config) and self.hash() == other.hash()

    def __hash__(self) -> int:
        return hash(self.hash())

    def __reduce__(self):
        # Pickled as its TOML (what run folders record), read back and validated: the same
        # config, hash for hash, in another process (multiprocessing, Ray, Dask).
        return (_config_from_toml, (self.to_toml(),))


def _config_from_toml(text: str) -> Config:
    return Config.from_toml_str(text)


def compress(x: Any, k1: int, k2: int) -> "_npt.NDArray[_np.float64]":
    """The orthonormal 2D DCT-II of ``x`` (shape (N, M); float64, or float32/float16/integer
    upcast to float64), top-left ``k1 x k2`` block, flattened row-major (as scope-dct and
    SCOPE's policy inputs).

    ``X[u, v] = a(u) b(v) sum_{n,m} x[n, m] cos(pi (2n + 1) u / 2N) cos(pi (2m + 1) v / 2M)``
    with ``a(0) = sqrt(1/N)``, ``a(u>0) = sqrt(2/N)`` (likewise ``b`` with M): scipy's
    ``dctn(x, norm="ortho")[:k1, :k2].ravel()``.
    """
    a = _args.float64("x", x)
    if a.ndim != 2:
        raise ValueError(f"x: {a.ndim} dimensions, need 2 (N, M)")
    n, m = a.shape
    k1 = _args.integer("k1", k1, 1, max(n, 1), f"1 to N = {n} (x's rows)")
    k2 = _args.integer("k2", k2, 1, max(m, 1), f"1 to M = {m} (x's columns)")
    return _scope.compress(_np.ascontiguousarray(a), k1, k2)


def _genomes(genomes: Any) -> "_np.ndarray":
    a = _args.float64("genomes", genomes)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2:
        raise ValueError(f"genomes: {a.ndim} dimensions, need (B, genome_len)")
    return _np.ascontiguousarray(a)


class Evaluator:
    """A pool of ``jobs`` simulators of ``config`` that evaluates genomes on Rust threads,
    with the GIL released.

    In reset mode every genome's trial is a fresh simulator's: a pure function of (config,
    seed, genome), bit-identical to ``scope simulate --genome ... --mode reset`` and the same
    for any ``jobs``. In continuous mode (the paper's) each simulator carries its robot from
    trial to trial, as the CLI's run does: genome ``i`` of a batch goes to simulator
    ``i % jobs``, each in order, so results are deterministic for a given ``jobs``.
    ``seed`` overrides the config's ``run.seed`` (the sensor-noise and condition streams).
    ``jobs``: threads, every core when None or -1 (joblib's convention).

    Picklable (for multiprocessing, Ray, Dask) as its config, ``jobs`` and ``seed``: a copy
    in another process gives the same reset-mode results; in continuous mode its robots
    start from the start, as a new Evaluator's do (the robots' state is not carried over).
    """

    def __init__(self, config: Config, jobs: Optional[int] = None, seed: Optional[int] = None):
        if not isinstance(config, Config):
            raise TypeError(f"config: a scope.Config, not {type(config).__name__}")
        self._seed = _args.seed("seed", seed)
        self._e = _scope.Evaluator(config._c, _args.jobs(jobs), self._seed)
        self.config = config

    def __reduce__(self):
        # Pickled as (config, jobs, seed), with jobs as resolved here (so that a continuous-mode
        # evaluator deals genomes to the same number of simulators in another process, on a
        # machine with other cores). The simulators' state is not pickled: in continuous mode
        # the copy's robots start from the start, as a new Evaluator's do; in reset mode every
        # trial is a fresh simulator's anyway, so the copy gives the same results.
        return (Evaluator, (self.config, self.jobs, self._seed))

    @property
    def genome_len(self) -> int:
        """Genes per genome."""
        return self._e.genome_len

    @property
    def jobs(self) -> int:
        """Threads."""
        return self._e.jobs

    @overload
    def evaluate(
        self, genomes: Any, details: "Literal[False]" = ..., progress: Optional[Callable[[int, int], Any]] = ...,
        seed: Optional[int] = ...,
    ) -> "_npt.NDArray[_np.float64]": ...

    @overload
    def evaluate(
        self, genomes: Any, details: "Literal[True]", progress: Optional[Callable[[int, int], Any]] = ...,
        seed: Optional[int] = ...,
    ) -> Dict[str, "_np.ndarray"]: ...

    @overload
    def evaluate(
        self, genomes: Any, details: bool = ..., progress: Optional[Callable[[int, int], Any]] = ...,
        seed: Optional[int] = ...,
    ) -> Union["_npt.NDArray[_np.float64]", Dict[str, "_np.ndarray"]]: ...

    def evaluate(
        self, genomes: Any, details: bool = False, progress: Optional[Callable[[int, int], Any]] = None,
        seed: Optional[int] = None,
    ) -> Union["_npt.NDArray[_np.float64]", Dict[str, "_np.ndarray"]]:
        """One 15 s trial per genome.

        ``genomes``: shape (B, genome_len) (or one genome of shape (genome_len,)), float64;
        float32, float16 and integer arrays are upcast to float64 (exact), other dtypes
        (bool, complex, strings, objects) are a ``TypeError``.
        Returns the distances in metres per trial, shape (B,) (0 for a trial the simulator
        stopped as a fault: the fitness the GA is told), or with ``details=True`` a dict of
        arrays: ``distance_m``, ``raw_distance_m``, ``tipped_over``, ``fault``,
        ``fault_reason``, ``height_min_m``, ``height_max_m``, ``dx_m``, ``dy_m`` (the
        body's ground-plane displacement, raw_distance_m = sqrt(dx² + dy²)), ``rate_clamps``,
        ``limit_clamps``, ``tip_reset``.

        ``progress``: called as ``progress(done, total)`` (trials finished, genomes) about every
        0.1 s while the trials run and once at the end, e.g. for tqdm:
        ``bar = tqdm(total=len(g)); ev.evaluate(g, progress=lambda d, n: bar.update(d - bar.n))``.
        An exception it raises stops the trials and propagates.

        ``seed``: this call's trials draw their sensor noise and conditions (random pushes)
        from ``seed``'s streams instead of the evaluator's (reset mode only; the evaluator is
        left as it was). The same genomes with the same ``seed`` give the same trials, and
        equal ``Evaluator(config, seed=seed)``'s whenever the inputs draw nothing from the run
        seed (the DCT, raw and open-loop inputs); ``seed=None`` is the evaluator's own.

        Ctrl-C raises ``KeyboardInterrupt`` within about 0.1 s plus one trial (the trials stop
        before their next one; the batch's results are not returned). A continuous-mode
        evaluator is then wherever its robots stopped: make a new one to repeat its results.
        """
        if progress is not None and not callable(progress):
            raise TypeError(f"progress: a callable (done, total), not {type(progress).__name__}")
        return self._e.evaluate(_genomes(genomes), bool(details), progress, _args.seed("seed", seed))


class Simulator:
    """One robot of ``config``, for single trials (its sensor-noise and condition streams
    seeded from the config's run seed, as a run's)."""

    def __init__(self, config: Config):
        if not isinstance(config, Config):
            raise TypeError(f"config: a scope.Config, not {type(config).__name__}")
        self._s = _scope.Simulator(config._c)
        self.config = config

    def run_trial(self, genome: Any = None, params: Any = None) -> Dict[str, Any]:
        """One trial of a genome (the config's policy) or of constant gait ``params`` (phase,
        amplitude, offset per motor: 54 for the Mantis); float64, or float32/integer upcast. Returns ``distance_m``,
        ``tipped_over``, ``fault`` (None or the reason), ``height_min_m``, ``height_max_m``,
        ``dx_m``, ``dy_m`` (the displacement whose length is ``distance_m``), ``rate_clamps``,
        ``limit_clamps``, ``tip_reset``."""
        def vec(name: str, v: Any) -> Optional["_np.ndarray"]:
            if v is None:
                return None
            a = _args.float64(name, v)
            if a.ndim != 1:
                raise ValueError(f"{name}: {a.ndim} dimensions, need 1")
            return _np.ascontiguousarray(a)

        return self._s.run_trial(vec("genome", genome), vec("params", params))

    @property
    def trials(self) -> int:
        """Trials run so far."""
        return self._s.trials

    @property
    def legs(self) -> list:
        """The robot's legs, in order (the rows of the pose history)."""
        return self._s.legs

    def joint_angles(self) -> "_np.ndarray":
        """The current joint angles (rad), in motor order."""
        return self._s.joint_angles()

    def pose_history(self) -> "_np.ndarray":
        """The pose history the policy saw last: legs x (9 · frames), newest frame first."""
        h = self._s.pose_history()
        return h.reshape(len(self.legs), -1)


def evolve(
    config: Config,
    out: Union[str, _Path],
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
) -> Dict[str, Any]:
    """The CLI's run loop (``scope evolve``) into the run folder ``out``: checkpoints, resume,
    the same files, and the same lock (a folder another process writes is refused). Ctrl-C
    checkpoints the run and raises ``KeyboardInterrupt``; ``resume=True`` continues it.
    Returns ``summary.json`` as a dict."""
    if not isinstance(config, Config):
        raise TypeError(f"config: a scope.Config, not {type(config).__name__}")
    return _json.loads(_scope.evolve_json(config._c, str(out), resume, force, progress))


def load_genome(path: Union[str, _Path]) -> "tuple[Config, _np.ndarray]":
    """A run's ``best.json`` (or ``final.json``): ``(config, genome)``, the run's effective
    config and the genes, ready for :class:`Evaluator` or :class:`Simulator`."""
    c, g = _scope.load_genome(str(path))
    return Config(c), g

# With Gymnasium installed, `import scope` registers scope/Mantis-v0 and scope/Quadruped-v0
# (Gymnasium 1.x no longer loads plugins by itself; `gymnasium.make("scope.envs:scope/Mantis-v0")`
# works without importing scope first).

if _ilu.find_spec("gymnasium") is not None:
    from . import envs as _envs  # noqa: E402,F401
