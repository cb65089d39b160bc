"""The Python layer against independent references: scipy's DCT, the scope CLI (bit-identical
trials, `scope export`'s table), pycma, and bad input as ValueError/TypeError."""

import fcntl
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import scope

ROOT = Path(__file__).resolve().parents[2]
BEST = ROOT / "docs/results/default-physics/best-scope.json"


def scope_bin() -> str:
    """The CLI built from this checkout (`SCOPE_BIN`, else target/release, else target/debug)."""
    env = os.environ.get("SCOPE_BIN")
    if env:
        return env
    for p in ("target/release/scope", "target/debug/scope"):
        if (ROOT / p).exists():
            return str(ROOT / p)
    pytest.skip("no scope binary: cargo build -p scope")


def short(cfg: scope.Config, steps: int = 120, **sim) -> scope.Config:
    """Short trials (this tests the layer, not the gait)."""
    return cfg.with_overrides({"sim": {"trial_steps": steps, **sim}})


def test_compress_is_scipys_orthonormal_dct_block():
    from scipy.fft import dctn

    rng = np.random.default_rng(3)
    for n, m, k1, k2 in [(6, 450, 6, 9), (4, 300, 2, 12), (5, 7, 5, 7)]:
        x = rng.normal(size=(n, m))
        ref = dctn(x, type=2, norm="ortho")[:k1, :k2].ravel()
        z = scope.compress(x, k1, k2)
        assert z.shape == (k1 * k2,)
        np.testing.assert_allclose(z, ref, rtol=0, atol=1e-12)
    # Parseval: the whole block keeps the energy.
    x = rng.normal(size=(6, 50))
    assert np.isclose(np.sum(scope.compress(x, 6, 50) ** 2), np.sum(x**2))
    # A non-contiguous view is the same matrix.
    big = rng.normal(size=(6, 100))
    np.testing.assert_array_equal(scope.compress(big[:, ::2], 6, 9), scope.compress(big[:, ::2].copy(), 6, 9))


def test_config_basics_and_errors_name_the_field():
    cfg = scope.Config.preset("paper")
    assert cfg.genome_len == 108 and cfg.active_genes == 108 and cfg.method == "scope"
    raw = cfg.with_overrides({"run": {"method": "raw"}, "sim": {"mode": "reset"}})
    assert raw.method == "raw" and raw.mode == "reset" and raw.genome_len > 108
    assert scope.Config.from_toml_str(raw.to_toml()) == raw
    with pytest.raises(ValueError, match="run.generations"):
        cfg.with_overrides({"run": {"generations": 0}})
    with pytest.raises(ValueError, match="metod"):
        cfg.with_overrides({"run": {"metod": "raw"}})
    with pytest.raises(ValueError, match="sim.push.force_n = -5"):
        cfg.with_overrides({"sim": {"push": {"force_n": -5, "first_s": 1.0}}})
    with pytest.raises(ValueError, match="unknown preset"):
        scope.Config.preset("nope")
    with pytest.raises(TypeError):
        cfg.with_overrides([("run", 1)])


def test_the_release_preset_is_the_paper_with_the_releases_conventions():
    rel = scope.Config.preset("release")
    want = scope.Config.preset("paper").with_overrides(
        {"sim": {"coxa_sign": "release", "history_layout": "release", "window": "handover"}}
    )
    assert rel == want and rel != scope.Config.preset("paper")
    text = rel.to_toml()
    for line in ('coxa_sign = "release"', 'history_layout = "release"', 'window = "handover"'):
        assert line in text, text
    with pytest.raises(ValueError, match="coxa_sign"):
        rel.with_overrides({"sim": {"coxa_sign": "sideways"}})
    with pytest.raises(ValueError, match="sim.window"):
        rel.with_overrides({"sim": {"mode": "reset"}})
    # Continuous-mode evaluations under the hand-over window (every one after the first spans
    # 490 steps and starts with the predecessor's decision): reproducible from a fresh
    # evaluator, and not the paper preset's numbers (the Rust tests pin the window itself).
    cfg = short(rel, steps=150)
    g = np.random.default_rng(3).uniform(-1, 1, size=(3, cfg.genome_len))
    a = scope.Evaluator(cfg, jobs=1).evaluate(g)
    np.testing.assert_array_equal(a, scope.Evaluator(cfg, jobs=1).evaluate(g))
    b = scope.Evaluator(short(scope.Config.preset("paper"), steps=150), jobs=1).evaluate(g)
    assert not np.array_equal(a, b)


def test_reset_mode_evaluation_is_the_clis_trial_bit_for_bit():
    out = subprocess.run(
        [scope_bin(), "simulate", "--genome", str(BEST), "--mode", "reset", "--trials", "1"],
        check=True, capture_output=True, text=True,
    ).stdout
    cli = json.loads(out)["trials"][0]["distance_m"]
    cfg, genome = scope.load_genome(BEST)
    cfg = cfg.with_overrides({"sim": {"mode": "reset"}})
    for jobs in (1, 2):
        f = scope.Evaluator(cfg, jobs=jobs).evaluate(genome[None, :])
        assert f.shape == (1,) and f[0] == cli, (f[0], cli)
    r = scope.Simulator(cfg).run_trial(genome=genome)
    assert r["distance_m"] == cli and r["fault"] is None


def test_jobs_do_not_change_reset_mode_results_and_continuous_mode_is_deterministic():
    cfg = short(scope.Config.preset("paper"), mode="reset")
    g = np.random.default_rng(1).uniform(-1, 1, size=(6, cfg.genome_len))
    one = scope.Evaluator(cfg, jobs=1).evaluate(g)
    two = scope.Evaluator(cfg, jobs=2).evaluate(g)
    np.testing.assert_array_equal(one, two)
    assert len(set(one.tolist())) > 1
    d = scope.Evaluator(cfg, jobs=2).evaluate(g, details=True)
    np.testing.assert_array_equal(d["distance_m"], one)
    assert d["tipped_over"].dtype == bool and d["rate_clamps"].dtype == np.uint64
    # The displacement's length is the distance, to the bit (the simulator computes it so).
    np.testing.assert_array_equal(np.sqrt(d["dx_m"] ** 2 + d["dy_m"] ** 2), d["raw_distance_m"])
    cont = short(scope.Config.preset("paper"))
    a = scope.Evaluator(cont, jobs=2).evaluate(g)
    b = scope.Evaluator(cont, jobs=2).evaluate(g)
    np.testing.assert_array_equal(a, b)
    # Each simulator carries its robot on: a second batch differs from the first.
    ev = scope.Evaluator(cont, jobs=2)
    first, second = ev.evaluate(g), ev.evaluate(g)
    assert not np.array_equal(first, second)


def test_bad_genomes_are_errors_not_crashes():
    cfg = short(scope.Config.preset("paper"), mode="reset")
    ev = scope.Evaluator(cfg, jobs=1)
    with pytest.raises(ValueError, match="108"):
        ev.evaluate(np.zeros((2, 107)))
    with pytest.raises(TypeError, match="float64"):
        ev.evaluate(np.zeros((2, 108), dtype=np.complex128))
    bad = np.zeros((2, 108))
    bad[1, 5] = np.nan
    with pytest.raises(ValueError, match=r"genomes\[1, 5\]"):
        ev.evaluate(bad)
    with pytest.raises(ValueError, match="jobs = 0"):
        scope.Evaluator(cfg, jobs=0)
    sim = scope.Simulator(cfg)
    with pytest.raises(ValueError, match="exactly one"):
        sim.run_trial()
    with pytest.raises(ValueError, match="54"):
        sim.run_trial(params=np.zeros(3))
    with pytest.raises(ValueError, match="not finite"):
        scope.compress(np.full((6, 9), np.inf), 6, 9)
    with pytest.raises(TypeError):
        scope.compress(np.zeros((6, 9), dtype=object), 6, 9)


def test_a_pycma_loop_improves_the_mean():
    cma = pytest.importorskip("cma")
    cfg = short(scope.Config.preset("paper"), steps=300, mode="reset")
    ev = scope.Evaluator(cfg, jobs=2)
    es = cma.CMAEvolutionStrategy(np.zeros(cfg.genome_len), 0.577, {"popsize": 12, "seed": 3, "verbose": -9})
    means = []
    for _ in range(8):
        x = es.ask()
        f = ev.evaluate(np.array(x))
        es.tell(x, (-f).tolist())
        means.append(float(np.mean(f)))
    assert np.mean(means[-3:]) > np.mean(means[:3]), means


def test_evolve_writes_the_clis_run_folder_that_load_runs_reads_as_scope_export(tmp_path):
    cfg = scope.Config.preset("paper").with_overrides(
        {"run": {"generations": 3, "seed": 5}, "ga": {"population": 6, "tournament": 4}, "sim": {"trial_steps": 100}}
    )
    tree = tmp_path / "tree"
    for arm, method in (("scope", "scope"), ("raw", "raw")):
        for i in range(2):
            c = cfg.with_overrides({"run": {"method": method, "seed": 5 + i}})
            s = scope.evolve(c, tree / arm / f"run-{i:02d}", progress=False)
            assert s["finished"] and s["evaluations"] == 6 + 2 * 3
    # Resuming a finished run returns it as it is.
    again = scope.evolve(cfg.with_overrides({"run": {"seed": 5}}), tree / "scope" / "run-00", resume=True)
    assert again["best_so_far"] == json.loads((tree / "scope/run-00/summary.json").read_text())["best_so_far"]
    out = tmp_path / "e.parquet"
    subprocess.run([scope_bin(), "export", str(tree), "--out", str(out)], check=True, capture_output=True)
    ref = pq.read_table(out)
    t = scope.load_runs(tree)
    assert t.schema.equals(ref.schema), (t.schema, ref.schema)
    assert t.equals(ref)
    assert t.num_rows == 4 * 12
    # An arm folder and one run-<i> folder give their own rows of the same table.
    import pyarrow.compute as pc

    arm = scope.load_runs(tree / "scope")
    assert arm.equals(ref.filter(pc.equal(ref["arm"], "scope")))
    one = scope.load_runs(tree / "scope" / "run-01")
    assert one.equals(ref.filter(pc.and_(pc.equal(ref["arm"], "scope"), pc.equal(ref["run"], 1))))
    # A run folder of any other name (`scope evolve --out r1`) is its own arm, run 0, as
    # `scope export r1` says.
    r1 = tmp_path / "r1"
    scope.evolve(cfg, r1, progress=False)
    out1 = tmp_path / "r1.parquet"
    subprocess.run([scope_bin(), "export", str(r1), "--out", str(out1)], check=True, capture_output=True)
    t1 = scope.load_runs(r1)
    assert t1.equals(pq.read_table(out1))
    assert t1.column("arm").to_pylist() == ["r1"] * 12 and set(t1.column("run").to_pylist()) == {0}
    assert t1.column("seed").to_pylist() == [5] * 12


def test_load_runs_warns_about_what_it_skips_and_raises_on_nothing(tmp_path):
    good = tmp_path / "tree" / "a" / "run-0"
    bad = tmp_path / "tree" / "a" / "run-1"
    good.mkdir(parents=True)
    bad.mkdir()
    (good / "evaluations.csv").write_text("Generation,Individual,DistanceDifference,tag\n0,0,1.5,x\n0,1,2.5,\n")
    (bad / "evaluations.csv").write_text("Generation,Fitness\n0,1\n")
    with pytest.warns(UserWarning, match=r"skipped .*run-1: evaluations.csv has no Individual column"):
        t = scope.load_runs(tmp_path / "tree")
    assert t.column("fitness").to_pylist() == [1.5, 2.5]
    assert t.column("tag").to_pylist() == ["x", None]
    assert t.schema.field("seed").nullable and t.column("seed").null_count == 2
    with pytest.raises(ValueError, match="nothing to read.*no Individual column"):
        scope.load_runs(bad)
    with pytest.raises(ValueError, match="not a folder"):
        scope.load_runs(tmp_path / "missing")


def test_evolve_takes_the_run_folders_lock(tmp_path):
    cfg = scope.Config.preset("paper").with_overrides(
        {"run": {"generations": 1}, "ga": {"population": 6, "tournament": 4}, "sim": {"trial_steps": 50}}
    )
    d = tmp_path / "run"
    d.mkdir()
    with open(d / ".lock", "a+") as f:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(ValueError, match="lock|in use|another"):
            scope.evolve(cfg, d, progress=False)
    assert scope.evolve(cfg, d, progress=False)["finished"]


def test_the_type_stubs_cover_every_public_name_of_the_extension():
    # _scope.pyi is written by hand: every public function and class of the compiled module, and
    # every public attribute of each class, must have a stub (a class added to the extension
    # without one fails here).
    import ast

    import scope._scope as ext

    stub = ast.parse((ROOT / "python/scope/_scope.pyi").read_text())
    top = {n.name: n for n in stub.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    public = [n for n in dir(ext) if not n.startswith("_")]
    assert public, "the extension exports nothing?"
    for name in public:
        assert name in top, f"scope._scope.{name} has no stub in _scope.pyi"
        obj = getattr(ext, name)
        if isinstance(obj, type):
            members = {m.name for m in top[name].body if isinstance(m, ast.FunctionDef)}
            for attr in (a for a in dir(obj) if not a.startswith("_")):
                assert attr in members, f"scope._scope.{name}.{attr} has no stub"


def test_a_per_call_seed_draws_fresh_noise_that_a_fresh_evaluator_of_that_seed_draws():
    cfg = scope.Config.preset("paper").with_overrides(
        {"sim": {"mode": "reset", "trial_steps": 100, "sensor_noise_rad": 0.05}, "run": {"seed": 3}}
    )
    ev = scope.Evaluator(cfg, jobs=2)
    g = np.random.default_rng(0).uniform(-1, 1, (3, ev.genome_len))
    base = ev.evaluate(g)
    fresh = ev.evaluate(g, seed=11)
    assert not np.array_equal(fresh, base)
    # The same as an evaluator made with that seed, and the same again on a second call.
    assert np.array_equal(fresh, scope.Evaluator(cfg, jobs=1, seed=11).evaluate(g))
    assert np.array_equal(ev.evaluate(g, seed=11), fresh)
    # The evaluator itself is unchanged.
    assert np.array_equal(ev.evaluate(g), base)
    with pytest.raises(ValueError, match="seed"):
        ev.evaluate(g, seed=-1)
    cont = scope.Evaluator(cfg.with_overrides({"sim": {"mode": "continuous"}}))
    with pytest.raises(ValueError, match="reset"):
        cont.evaluate(g, seed=1)
