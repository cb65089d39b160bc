"""What Python code expects of a library: errors it can catch (ValueError naming the field, no
OverflowError, no command-line advice), numpy arrays as users hold them, picklable objects."""

import re

import numpy as np
import pytest

import scope


def short(steps: int = 60, **sim) -> scope.Config:
    return scope.Config.preset("paper").with_overrides({"sim": {"trial_steps": steps, "mode": "reset", **sim}})


def test_negative_integers_are_value_errors_naming_the_argument():
    cfg = short()
    for kwargs, name in (({"jobs": -2}, "jobs = -2"), ({"jobs": 0}, "jobs = 0"), ({"seed": -1}, "seed = -1")):
        with pytest.raises(ValueError, match=name):
            scope.Evaluator(cfg, **kwargs)
    with pytest.raises(ValueError, match="seed = 18446744073709551616"):
        scope.Evaluator(cfg, seed=2**64)
    with pytest.raises(TypeError, match="seed: an integer, not float"):
        scope.Evaluator(cfg, seed=1.5)
    x = np.zeros((6, 9))
    with pytest.raises(ValueError, match=r"k1 = -1: allowed 1 to N = 6"):
        scope.compress(x, -1, 9)
    with pytest.raises(ValueError, match=r"k2 = 10: allowed 1 to M = 9"):
        scope.compress(x, 6, 10)
    # numpy integers are integers.
    assert scope.compress(x, np.int64(2), np.uint8(3)).shape == (6,)
    assert scope.Evaluator(cfg, jobs=np.int32(1), seed=np.uint64(2**63)).jobs == 1


def test_jobs_minus_one_is_every_core_as_for_joblib():
    cfg = short()
    every = scope.Evaluator(cfg).jobs
    assert every >= 1 and scope.Evaluator(cfg, jobs=-1).jobs == every
    assert scope.Evaluator(cfg, jobs=1).jobs == 1


def test_a_nan_in_an_override_names_its_field():
    cfg = scope.Config.preset("paper")
    with pytest.raises(ValueError, match=r"overrides: sim.push.force_n = nan: not a finite number"):
        cfg.with_overrides({"sim": {"push": {"force_n": float("nan"), "first_s": 1.0}}})
    with pytest.raises(ValueError, match=r"overrides: sim.physics_dt_s = inf"):
        cfg.with_overrides({"sim": {"physics_dt_s": np.float64("inf")}})
    with pytest.raises(TypeError, match=r"overrides: run.seed: object is not a config value"):
        cfg.with_overrides({"run": {"seed": object()}})
    # numpy scalars are the numbers they hold, numpy arrays lists.
    c = cfg.with_overrides({"run": {"seed": np.int64(7)}, "sim": {"trial_steps": np.int32(50)}})
    assert c.seed == 7 and c == cfg.with_overrides({"run": {"seed": 7}, "sim": {"trial_steps": 50}})
    c = cfg.with_overrides({"compression": {"block3d": np.array([4, 2, 2])}})
    assert c == cfg.with_overrides({"compression": {"block3d": [4, 2, 2]}}) and c != cfg
    with pytest.raises(ValueError, match=r"overrides: compression.block3d\[1\] = nan"):
        cfg.with_overrides({"compression": {"block3d": np.array([4.0, np.nan, 2.0])}})
    # A negative number where the config wants a count names the field too.
    with pytest.raises(ValueError, match=r"run.seed = -1: invalid value"):
        cfg.with_overrides({"run": {"seed": -1}})


def test_a_model_typo_is_caught_when_the_config_is_made_and_lists_the_built_in_models():
    cfg = scope.Config.preset("paper")
    with pytest.raises(ValueError, match=r'sim.model = "mantsi": neither a built-in model \(mantis, mantis-16ms, quadruped\) nor a file'):
        cfg.with_overrides({"sim": {"model": "mantsi"}})
    with pytest.raises(ValueError, match="sim.model"):
        scope.Config.from_toml_str('[sim]\nmodel = "no/such/robot.xml"\n')
    assert cfg.with_overrides({"sim": {"model": "quadruped"}}).genome_len > 0


def test_python_errors_give_python_advice_not_command_line_flags(tmp_path):
    cfg = scope.Config.preset("paper").with_overrides(
        {"run": {"generations": 1}, "ga": {"population": 6, "tournament": 4}, "sim": {"trial_steps": 30}}
    )
    d = tmp_path / "run"
    scope.evolve(cfg, d, progress=False)
    with pytest.raises(ValueError) as e:
        scope.evolve(cfg, d, progress=False)
    assert "force=True" in str(e.value) and "--" not in str(e.value), e.value
    with pytest.raises(ValueError) as e:
        scope.evolve(cfg.with_overrides({"run": {"seed": 9}}), d, resume=True, progress=False)
    assert "force=True" in str(e.value) and "--" not in str(e.value), e.value
    with pytest.raises(ValueError) as e:
        scope.Config.preset("nope")
    assert "Config.from_toml" in str(e.value) and "--" not in str(e.value), e.value
    # force=True does what the message says.
    assert scope.evolve(cfg, d, force=True, progress=False)["finished"]


def test_float32_and_integer_genomes_are_upcast_and_other_dtypes_refused():
    cfg = short()
    ev = scope.Evaluator(cfg, jobs=1)
    g = np.random.default_rng(4).uniform(-1, 1, size=(3, cfg.genome_len)).astype(np.float32)
    # float32 values are exactly float64 values: the same trials as the float64 array.
    np.testing.assert_array_equal(ev.evaluate(g), ev.evaluate(g.astype(np.float64)))
    ints = np.ones((2, cfg.genome_len), dtype=np.int64)
    np.testing.assert_array_equal(ev.evaluate(ints), ev.evaluate(ints.astype(np.float64)))
    np.testing.assert_array_equal(ev.evaluate(ints.tolist()), ev.evaluate(ints.astype(np.float64)))
    for bad in (np.zeros((2, cfg.genome_len), dtype=complex), np.zeros((2, cfg.genome_len), dtype=bool),
                np.full((2, cfg.genome_len), "1")):
        with pytest.raises(TypeError, match=f"genomes: dtype {bad.dtype}, need float64"):
            ev.evaluate(bad)
    x = np.arange(54, dtype=np.int32).reshape(6, 9)
    np.testing.assert_array_equal(scope.compress(x, 6, 9), scope.compress(x.astype(np.float64), 6, 9))
    sim = scope.Simulator(cfg)
    assert sim.run_trial(genome=g[0])["distance_m"] == scope.Simulator(cfg).run_trial(genome=g[0].astype(np.float64))["distance_m"]


def test_type_checkers_know_the_array_form_from_the_dict_form(tmp_path):
    # mypy reads the package's annotations (py.typed): evaluate() is an ndarray, evaluate(…,
    # details=True) a dict, load_runs a pyarrow Table.
    api = pytest.importorskip("mypy.api")
    src = tmp_path / "use.py"
    src.write_text(
        "import numpy as np, scope\n"
        "ev = scope.Evaluator(scope.Config.preset('paper'))\n"
        "g = np.zeros((2, ev.genome_len))\n"
        "reveal_type(ev.evaluate(g))\n"
        "reveal_type(ev.evaluate(g, details=True))\n"
        "ev.evaluate(g).shape\n"
        "ev.evaluate(g, details=True)['distance_m']\n"
    )
    out, err, code = api.run([str(src), "--cache-dir", str(tmp_path / "cache"), "--no-error-summary",
                              "--follow-imports", "silent", "--ignore-missing-imports"])
    lines = [l for l in out.splitlines() if "Revealed type" in l]
    assert len(lines) == 2, out + err
    assert "numpy.ndarray" in lines[0] and "float64" in lines[0], lines[0]
    assert re.search(r"dict\[(builtins\.)?str, numpy\.ndarray", lines[1]), lines[1]
    # No error: `.shape` of the array form and `["distance_m"]` of the dict form type-check
    # (with a Union return, both would be errors).
    assert code == 0, out + err
    # pyarrow has no type stubs, so mypy sees Any there; the annotation itself is the Table.
    import typing

    import pyarrow as pa

    assert typing.get_type_hints(scope.load_runs)["return"] is pa.Table


def test_config_and_evaluator_pickle_and_a_process_pool_gives_one_process_results():
    import copy
    import multiprocessing as mp
    import pickle

    cfg = short(80).with_overrides({"run": {"seed": 11}, "sim": {"sensor_noise_rad": 0.01}})
    back = pickle.loads(pickle.dumps(cfg))
    assert back == cfg and back.to_toml() == cfg.to_toml() and back.seed == 11
    ev = scope.Evaluator(cfg, jobs=1, seed=4)
    g = np.random.default_rng(5).uniform(-1, 1, size=(8, cfg.genome_len))
    one = ev.evaluate(g)
    clone = pickle.loads(pickle.dumps(ev))
    assert clone.jobs == 1 and clone.config == cfg and clone._seed == 4
    np.testing.assert_array_equal(clone.evaluate(g), one)
    np.testing.assert_array_equal(copy.deepcopy(ev).evaluate(g), one)
    # The seed travels: another seed's noise gives other distances.
    assert not np.array_equal(scope.Evaluator(cfg, jobs=1, seed=5).evaluate(g), one)
    # A pool of spawned processes (each unpickles the evaluator), 2 genomes per task.
    with mp.get_context("spawn").Pool(2) as pool:
        parts = pool.map(ev.evaluate, np.split(g, 4))
    np.testing.assert_array_equal(np.concatenate(parts), one)
    # Continuous mode: the copy starts its robots afresh, as a new evaluator of the same
    # config, jobs and seed does (not where the original's robots are now).
    cont = scope.Config.preset("paper").with_overrides({"sim": {"trial_steps": 60}})
    ev = scope.Evaluator(cont, jobs=2, seed=3)
    first = ev.evaluate(g)
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(ev)).evaluate(g), first)
    assert not np.array_equal(ev.evaluate(g), first)


def test_the_multiprocessing_example_runs(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "multiprocessing_pool.py"
    r = subprocess.run([sys.executable, str(example)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "distances (m):" in r.stdout, r.stdout + r.stderr


def test_the_ray_example_gives_one_process_results(tmp_path):
    # Ray is a test extra: its tasks unpickle the evaluator in Ray's worker processes.
    import subprocess
    import sys
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "ray_tasks.py"
    r = subprocess.run([sys.executable, str(example)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "distances (m):" in r.stdout, r.stdout + r.stderr


def test_a_progress_callback_sees_the_trials_finish_and_can_stop_them():
    cfg = short(470)
    g = np.random.default_rng(6).uniform(-1, 1, size=(24, cfg.genome_len))
    for mode in ("reset", "continuous"):
        c = cfg.with_overrides({"sim": {"mode": mode}})
        calls = []
        f = scope.Evaluator(c, jobs=2).evaluate(g, progress=lambda d, n: calls.append((d, n)))
        # Watching changes nothing.
        np.testing.assert_array_equal(f, scope.Evaluator(c, jobs=2).evaluate(g))
        assert calls[-1] == (24, 24) and all(n == 24 for _, n in calls), calls
        assert [d for d, _ in calls] == sorted({d for d, _ in calls}), calls  # rising, no repeats
        assert len(calls) >= 2, calls  # ~0.3 s of trials: at least one report before the end

    class Enough(Exception):
        pass

    def stop(done, total):
        raise Enough(f"{done} of {total}")

    with pytest.raises(Enough):
        scope.Evaluator(cfg, jobs=1).evaluate(g, progress=stop)
    with pytest.raises(TypeError, match="progress: a callable"):
        scope.Evaluator(cfg, jobs=1).evaluate(g, progress=3)


def test_ctrl_c_during_evaluate_raises_keyboard_interrupt_within_a_second(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    # 3000 full trials at jobs=1 take about a minute; SIGINT comes once they are running.
    script = tmp_path / "long.py"
    script.write_text(
        "import sys, time, numpy as np, scope\n"
        "cfg = scope.Config.preset('paper').with_overrides({'sim': {'mode': 'reset'}})\n"
        "g = np.random.default_rng(0).uniform(-1, 1, size=(3000, cfg.genome_len))\n"
        "ev = scope.Evaluator(cfg, jobs=1)\n"
        "print('running', flush=True)\n"
        "try:\n"
        "    ev.evaluate(g)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', time.monotonic(), flush=True)\n"
        "    sys.exit(3)\n"
        "print('finished', flush=True)\n"
    )
    p = subprocess.Popen([sys.executable, str(script)], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "running"
        time.sleep(1.0)
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
    finally:
        p.kill()
    assert p.returncode == 3, (out, err)
    caught = float(out.split()[1])
    assert caught - sent < 1.0, f"KeyboardInterrupt {caught - sent:.2f} s after SIGINT"


def test_version_is_the_wheels():
    from importlib.metadata import version

    assert scope.__version__ == version("scope-robotics") and scope.__version__.count(".") == 2


def test_importing_from_inside_the_source_folder_says_to_run_from_elsewhere():
    import subprocess
    import sys
    from pathlib import Path

    src = Path(__file__).resolve().parents[1]  # python/, where ./scope is the source package
    r = subprocess.run([sys.executable, "-c", "import scope"], cwd=src, capture_output=True, text=True)
    assert r.returncode != 0
    assert "source folder" in r.stderr and "Run Python from another folder" in r.stderr, r.stderr
    assert "circular import" not in r.stderr, r.stderr
