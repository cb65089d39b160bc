"""The Gymnasium environments: Gymnasium's own conformance check, bit-identical episodes, the
step API against a whole trial, and the vector form against single environments."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import scope  # noqa: E402
import scope.envs  # noqa: E402,F401


def test_check_env_passes_for_both_robots_and_both_observations():
    from gymnasium.utils.env_checker import check_env

    for name, obs in (("scope/Mantis-v0", "scope"), ("scope/Mantis-v0", "raw"), ("scope/Quadruped-v0", "scope")):
        env = gym.make(name, obs=obs, overrides={"sim": {"trial_steps": 120}})
        check_env(env.unwrapped, skip_render_check=True)
        assert env.observation_space.shape == ((54,) if obs == "scope" and "Mantis" in name else env.observation_space.shape)
    raw = gym.make("scope/Mantis-v0", obs="raw")
    assert raw.observation_space.shape == (6 * 450,)
    assert raw.action_space.shape == (54,)
    with pytest.raises(ValueError, match="obs"):
        gym.make("scope/Mantis-v0", obs="pixels")


def episode(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    total = 0.0
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        total += r
        out.append(obs)
        assert set(info) == {"distance_m", "step", "frame", "fault"}
        if term or trunc:
            return np.array(out), total, info, term, trunc
    return np.array(out), total, info, False, False


def test_the_same_seed_and_actions_give_the_same_episode_and_its_return_is_the_trials_distance():
    steps = 200
    env = gym.make("scope/Mantis-v0", overrides={"sim": {"trial_steps": steps}})
    rng = np.random.default_rng(0)
    a = rng.uniform(-0.3, 0.3, size=(1, 54)).repeat(steps, axis=0)
    o1, r1, i1, _, trunc = episode(env, 3, a)
    o2, r2, i2, _, _ = episode(env, 3, a)
    np.testing.assert_array_equal(o1, o2)
    assert r1 == r2 and trunc
    # The return telescopes to the trial's distance, and a constant action is a constant gait:
    # the same trial as Simulator.run_trial of those parameters, bit for bit.
    assert abs(r1 - i1["distance_m"]) < 1e-12
    cfg = scope.Config.preset("paper").with_overrides({"sim": {"trial_steps": steps, "mode": "reset"}})
    one = scope.envs._scope.Env(cfg._c, "scope", 0)
    lo_hi = np.array([[-15, 15], [40, 80], [-150, -105]] * 6, dtype=float) * np.pi / 180
    mid, half = lo_hi.mean(axis=1), (lo_hi[:, 1] - lo_hi[:, 0]) / 2
    p = np.empty(54)
    p[0::3] = np.pi * a[0, 0::3]
    p[1::3] = half * a[0, 1::3]
    p[2::3] = mid + half * a[0, 2::3]
    d = scope.Simulator(cfg).run_trial(params=p)["distance_m"]
    assert d == i1["distance_m"], (d, i1["distance_m"])
    del one


def test_the_vector_env_steps_each_robot_as_its_single_env_and_autoresets_next_step():
    steps = 60
    over = {"sim": {"trial_steps": steps}}
    vec = gym.make_vec("scope/Mantis-v0", num_envs=3, vectorization_mode="vector_entry_point", overrides=over)
    assert vec.observation_space.shape == (3, 54) and vec.action_space.shape == (3, 54)
    rng = np.random.default_rng(1)
    acts = rng.uniform(-0.5, 0.5, size=(steps, 3, 54))
    obs, _ = vec.reset(seed=10)
    rewards = []
    for t in range(steps):
        obs, r, term, trunc, info = vec.step(acts[t])
        rewards.append(r)
    assert trunc.all() or term.any()
    # Robot i is the single env with seed 10 + i.
    single = gym.make("scope/Mantis-v0", overrides=over)
    for i in range(3):
        _, total, _, _, _ = episode(single, 10 + i, acts[:, i])
        assert np.isclose(sum(r[i] for r in rewards), total, rtol=0, atol=0), i
    # Next-step autoreset: the step after the end resets, reward 0.
    obs2, r2, term2, trunc2, info2 = vec.step(acts[0])
    assert (r2 == 0).all() and info2["autoreset"].all() and not term2.any() and not trunc2.any()
    vec.close()


def test_xml_file_loads_a_users_own_robot_file():
    # The built-in Mantis is assets/mantis.xml: the same file given as a user's own robot walks
    # the same episode, bit for bit; a missing file is a ValueError naming sim.model.
    import pathlib

    xml = pathlib.Path(__file__).resolve().parents[2] / "assets" / "mantis.xml"
    over = {"sim": {"trial_steps": 80}}
    a = np.random.default_rng(2).uniform(-0.5, 0.5, size=(80, 54))
    o1, r1, _, _, _ = episode(gym.make("scope/Mantis-v0", overrides=over), 4, a)
    o2, r2, _, _, _ = episode(gym.make("scope/Mantis-v0", xml_file=str(xml), overrides=over), 4, a)
    np.testing.assert_array_equal(o1, o2)
    assert r1 == r2
    with pytest.raises(ValueError, match=r"sim.model = .*no-such-robot.xml.*: neither a built-in model .* nor a file"):
        gym.make("scope/Mantis-v0", xml_file=str(xml.with_name("no-such-robot.xml")))


def test_an_episode_ends_terminated_not_truncated_when_the_robot_tips_over():
    # The Mantis weighs 236 kg on feet of friction 12, so it slides only under more than
    # 12 x 236 kg x g = 28 kN: a 30 kN shove of the torso at 0.5 s throws it over. The episode
    # then ends with terminated (not truncated), before the trial's last step.
    over = {"sim": {"push": {"force_n": 30000.0, "duration_s": 0.3, "first_s": 0.5, "direction": 90.0}}}
    env = gym.make("scope/Mantis-v0", overrides=over)
    _, _, info, term, trunc = episode(env, 0, np.zeros((470, 54)))
    assert term and not trunc, info
    assert info["step"] < 469, info
    # Without the shove the same episode runs to its truncation.
    _, _, info, term, trunc = episode(gym.make("scope/Mantis-v0"), 0, np.zeros((470, 54)))
    assert trunc and not term, info


def test_bad_integers_are_value_errors_naming_them():
    with pytest.raises(ValueError, match="num_envs = -1"):
        gym.make_vec("scope/Mantis-v0", num_envs=-1, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="jobs = -3"):
        gym.make_vec("scope/Mantis-v0", num_envs=2, vectorization_mode="vector_entry_point", jobs=-3)
    env = gym.make("scope/Mantis-v0")
    with pytest.raises(ValueError, match="seed = -1"):
        env.reset(seed=-1)


def test_gymnasiums_order_nan_actions_step_before_reset_and_after_the_end_are_errors():
    env = scope.envs.MantisEnv(overrides={"sim": {"trial_steps": 5}})
    zero = np.zeros(54)
    with pytest.raises(gym.error.ResetNeeded, match="step before reset"):
        env.step(zero)
    env.reset(seed=0)
    bad = zero.copy()
    bad[7] = np.nan
    with pytest.raises(ValueError, match=r"action\[7\] = NaN is not finite"):
        env.step(bad)
    bad[7] = -np.inf
    with pytest.raises(ValueError, match=r"action\[7\] = -inf is not finite"):
        env.step(bad)
    # A refused action did not step the robot: the episode still has all its 5 steps.
    for t in range(5):
        _, _, term, trunc, info = env.step(zero)
        assert info["step"] == t and term is False and trunc == (t == 4), (t, info)
    with pytest.raises(gym.error.ResetNeeded, match="after the episode ended"):
        env.step(zero)
    # reset starts the next one.
    env.reset()
    assert env.step(zero)[4]["step"] == 0


def test_the_vector_env_refuses_nan_actions_and_its_info_has_the_single_envs_keys():
    vec = scope.envs.MantisVectorEnv(num_envs=2, overrides={"sim": {"trial_steps": 3}})
    zeros = np.zeros((2, 54))
    with pytest.raises(gym.error.ResetNeeded, match="step before reset"):
        vec.step(zeros)
    vec.reset(seed=0)
    bad = zeros.copy()
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1, 2\] = NaN is not finite"):
        vec.step(bad)
    _, _, _, _, info = vec.step(zeros)
    assert set(info) == {"distance_m", "step", "frame", "fault", "autoreset"}, info
    assert (info["step"] == 0).all(), info  # the refused step moved no robot
    assert info["fault"].dtype == object and list(info["fault"]) == ["", ""]
    assert info["frame"].dtype == bool and info["distance_m"].shape == (2,)
