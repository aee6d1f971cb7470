"""dipc.envs: Gymnasium's own checker, seeding, the vector env against the single one, the
physics against dipc.simulate and a second integrator, the reward's closed form, the paper's
controller as a policy."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate

gym = pytest.importorskip("gymnasium")

import dipc  # noqa: E402
import dipc.envs  # noqa: E402
from dipc.errors import ConfigError, StateError  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SWINGUP = {"dipc": "dipc/DIPCSwingUp-v0", "pendubot": "dipc/PendubotSwingUp-v0",
           "triple": "dipc/TripleSwingUp-v0"}


def _rollout(env, seed, actions, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    out, rew, states = [obs], [], [env.unwrapped.state]
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs)
        rew.append(r)
        states.append(env.unwrapped.state)
        if term or trunc:
            break
    return np.array(out), np.array(rew), np.array(states)


@pytest.mark.parametrize("env_id", dipc.envs.ENV_IDS)
def test_gymnasium_env_checker_passes(env_id):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        check_env(gym.make(env_id).unwrapped)
    # the only warnings: the unbounded entries of the observation (cart position, rates)
    assert all("infinity" in str(w.message) for w in got), [str(w.message) for w in got]


def test_every_plant_with_a_swingup_task_is_registered_with_a_vector_entry_point():
    # every built-in plant (other tests may register more)
    assert set(dipc.envs.PLANTS.values()) == {"dipc", "pendubot", "triple"} <= set(dipc.plants())
    for env_id in dipc.envs.ENV_IDS:
        spec = gym.spec(env_id)
        assert spec.vector_entry_point == "dipc.envs.vector:PlantVectorEnv"
    # Gymnasium's module syntax imports the package and finds the id
    assert gym.make("dipc.envs:dipc/DIPCBalance-v0").unwrapped.settings.task == "balance"
    # the entry point named in pyproject.toml exists (Gymnasium < 1.0 loads it)
    import tomllib

    eps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"]
    mod, name = eps["gymnasium.envs"]["dipc"].split(":")
    assert getattr(__import__(mod, fromlist=[name]), name) is dipc.envs.register_envs


@pytest.mark.parametrize("plant", ["dipc", "pendubot", "triple"])
def test_the_same_seed_gives_the_same_episode_and_another_seed_another(plant):
    env = gym.make(SWINGUP[plant], noise_std=0.01)
    m = env.action_space.shape[0]
    acts = np.random.default_rng(3).uniform(-1, 1, (60, m))
    a, ra, _ = _rollout(env, 11, acts)
    b, rb, _ = _rollout(env, 11, acts)
    c, _, _ = _rollout(env, 12, acts)
    assert np.array_equal(a, b) and np.array_equal(ra, rb)
    assert not np.allclose(a[0], c[0])
    # reset without a seed continues the stream: a new start
    d, _, _ = _rollout(env, None, acts[:2])
    assert not np.allclose(d[0], a[0])


@pytest.mark.parametrize("plant", ["dipc", "pendubot", "triple"])
def test_the_vector_env_equals_single_envs_with_the_same_seeds_across_autoresets(plant):
    """Sub-env i of reset(seed=s) is the single env of reset(seed=s + i), episode after
    episode (NEXT_STEP autoreset), with sensor noise and delay."""
    n, kw = 4, {"duration": 0.2, "noise_std": 0.02, "delay": 2}
    vec = gym.make_vec(SWINGUP[plant], num_envs=n, **kw)
    assert isinstance(vec.unwrapped, dipc.envs.PlantVectorEnv)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    m = vec.single_action_space.shape[0]
    steps = 2 * 50 + 3       # two full episodes of 50 steps, their autoreset steps, and more
    acts = np.random.default_rng(5).uniform(-1, 1, (steps, n, m))
    obs, _ = vec.reset(seed=100)
    v_obs, v_rew, v_end = [obs], [], []
    for a in acts:
        obs, r, term, trunc, _ = vec.step(a)
        v_obs.append(obs)
        v_rew.append(r)
        v_end.append(term | trunc)
    v_obs, v_rew, v_end = np.array(v_obs), np.array(v_rew), np.array(v_end)
    assert v_end.sum(axis=0).tolist() == [2] * n
    # one thread runs the serial kernel: the same numbers
    one = gym.make_vec(SWINGUP[plant], num_envs=n, threads=1, **kw)
    assert np.array_equal(one.reset(seed=100)[0], v_obs[0])
    assert all(np.array_equal(one.step(a)[0], v_obs[k + 1]) for k, a in enumerate(acts[:60]))
    for i in range(n):
        env = gym.make(SWINGUP[plant], **kw)
        k = 0
        for episode in range(3):
            o, r, _ = _rollout(env, 100 + i if episode == 0 else None, acts[k:, i])
            seg = slice(k, k + len(o))
            assert np.array_equal(o, v_obs[seg, i]), (i, episode)
            assert np.array_equal(r, v_rew[k:k + len(r), i])
            k += len(o)  # the vector's autoreset step is the single env's reset
            if k >= steps:
                break


# three settings: a delayed noisy sensor, the direct sensor (the state itself), a balance task
# whose tilt limit ends episodes early; short rails and episodes so that every episode ends,
# the last two from exactly upright (balanced at the start); random actions beyond the box
STEP_SETTINGS = [
    ("dipc/DIPCSwingUp-v0", {"noise_std": 0.02, "delay": 2, "duration": 0.3, "rail": 0.1}),
    ("dipc/DIPCSwingUp-v0", {"duration": 0.3, "start": "upright", "start_noise": 0.0, "rail": 0.1}),
    ("dipc/TripleBalance-v0", {"noise_std": 0.01, "delay": 1, "duration": 0.1, "start_noise": 0.0})]


@pytest.mark.parametrize("env_id, kw", STEP_SETTINGS)
def test_the_parallel_step_equals_the_serial_one_and_single_envs_row_by_row(env_id, kw):
    """The vector env's parallel step (``step_batch``, ``prange`` over 8 rows) against its
    serial step (``step_rows``, threads=1) and against 8 single environments stepped one by
    one (row i: seed 7 + i, reset where the row's episode ended): observations, rewards, the
    terminated, truncated and success flags, bit for bit, over 300 steps of many episodes."""
    n, steps = 8, 300
    m = gym.make(env_id, **kw).action_space.shape[0]
    acts = np.random.default_rng(1).uniform(-1.2, 1.2, (steps, n, m))
    got = []
    for threads in (None, 1):
        vec = gym.make_vec(env_id, num_envs=n, threads=threads, **kw)
        obs, info = vec.reset(seed=7)
        rec = [[obs], [np.zeros(n)], [np.zeros(n, bool)], [np.zeros(n, bool)], [info["success"]]]
        for a in acts:
            obs, r, te, tr, info = vec.step(a)
            for seq, v in zip(rec, (obs, r, te, tr, info["success"]), strict=True):
                seq.append(v)
        got.append([np.array(seq) for seq in rec])
    for par, ser in zip(*got, strict=True):
        assert par.tobytes() == ser.tobytes()
    obs, rew, term, trunc, ok = got[0]
    assert term.any() and trunc.any()                 # the flags are exercised
    assert ok.any() == (kw.get("start_noise") == 0.0)
    env = gym.make(env_id, **kw)
    for i in range(n):
        (o, info), r, te, tr = env.reset(seed=7 + i), 0.0, False, False
        ended = False
        for k in range(steps + 1):
            if k and ended:   # the vector's autoreset step: the single env's reset
                (o, info), r, te, tr = env.reset(), 0.0, False, False
            elif k:
                o, r, te, tr, info = env.step(acts[k - 1, i])
            assert o.tobytes() == obs[k, i].tobytes(), (i, k)
            assert (r, te, tr, info["success"]) == (rew[k, i], term[k, i], trunc[k, i], ok[k, i])
            ended = k > 0 and (te or tr)


@pytest.mark.parametrize("plant", ["dipc", "triple"])
def test_same_step_autoreset_equals_gymnasiums_sync_vector_env_of_single_envs(plant):
    """SAME_STEP: the native vector env against Gymnasium's own SyncVectorEnv (SAME_STEP) of
    single envs: observations, rewards, flags, final observations and infos, bit for bit."""
    from gymnasium.vector import AutoresetMode, SyncVectorEnv

    n, kw = 3, {"duration": 0.1, "noise_std": 0.02, "delay": 1}
    vec = gym.make_vec(SWINGUP[plant], num_envs=n, autoreset_mode="same_step", **kw)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    ref = SyncVectorEnv([lambda: gym.make(SWINGUP[plant], **kw) for _ in range(n)],
                        autoreset_mode=AutoresetMode.SAME_STEP)
    m = vec.single_action_space.shape[0]
    acts = np.random.default_rng(8).uniform(-1, 1, (2 * 25 + 4, n, m))
    o1, _ = vec.reset(seed=40)
    o2, _ = ref.reset(seed=40)
    assert np.array_equal(o1, o2)
    ends = 0
    for a in acts:
        o1, r1, te1, tr1, i1 = vec.step(a)
        o2, r2, te2, tr2, i2 = ref.step(a)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
        assert np.array_equal(te1, te2) and np.array_equal(tr1, tr2)
        assert np.array_equal(i1["success"], i2["success"])
        end = te1 | tr1
        assert np.array_equal(i1.get("_final_obs", np.zeros(n, bool)),
                              i2.get("_final_obs", np.zeros(n, bool)))
        for i in np.flatnonzero(end):
            assert np.array_equal(i1["final_obs"][i], i2["final_obs"][i])
            assert i1["final_info"]["success"][i] == i2["final_info"]["success"][i]
        ends += int(end.sum())
    assert ends == 2 * n     # two time limits each (25 steps of 4 ms)


def test_bad_autoreset_mode_is_one_line():
    with pytest.raises(ConfigError, match="autoreset_mode.*NEXT_STEP or SAME_STEP"):
        gym.make_vec("dipc/DIPCSwingUp-v0", num_envs=2, autoreset_mode="sometimes")


def test_the_physics_equals_dipc_simulate_with_the_same_inputs():
    """The DIPC env's states equal dipc.simulate's (the Python engine, a controller replaying
    the env's inputs) for the same start, rate and substeps."""
    env = gym.make("dipc/DIPCSwingUp-v0", control_rate=200.0)
    acts = np.random.default_rng(8).uniform(-1, 1, (400, 2))
    env.reset(seed=2)
    s0 = env.unwrapped.state
    states, inputs = [s0], []
    for a in acts:
        _, _, term, _, info = env.step(a)
        states.append(info["state"])
        inputs.append(info["u"])
        assert not term
    inputs = np.array(inputs)
    np.testing.assert_allclose(inputs, acts * env.unwrapped.settings.u_max)

    class Replay:
        mode_names = ("open_loop",)
        mode_code = 0

        def reset(self):
            pass

        def __call__(self, t, y):
            k = int(round(t * 200.0))
            return tuple(inputs[k]) if k < len(inputs) else (0.0, 0.0)

    cfg = dipc.SimConfig(control_rate=200.0, u1_max=22.3, u2_max=6.35)
    traj = dipc.simulate(dipc.PAPER, Replay(), s0, len(acts) / 200.0, cfg, engine="python")
    assert cfg.substeps == env.unwrapped.settings.substeps == 5
    np.testing.assert_allclose(np.array(states), traj.states, rtol=0, atol=1e-12)


@pytest.mark.parametrize("plant", ["dipc", "pendubot", "triple"])
def test_the_physics_agrees_with_a_second_integrator_and_converges_as_rk4(plant):
    """Each hold interval integrated by solve_ivp (DOP853, tight) on the plant's derivative:
    the env's error is small and falls ~16x when its RK4 step halves (fourth order)."""

    def worst(substeps):
        env = gym.make(SWINGUP[plant], substeps=substeps)
        pl = env.unwrapped.plant
        acts = np.random.default_rng(1).uniform(-0.3, 0.3, (100, pl.n_input))   # 0.4 s
        env.reset(seed=4)
        s, dt, err = env.unwrapped.state, env.unwrapped.dt, 0.0
        for a in acts:
            _, _, _, _, info = env.step(a)
            sol = scipy.integrate.solve_ivp(lambda t, y, u=info["u"]: pl.derivative(y, u),
                                            (0, dt), s, method="DOP853", rtol=1e-12, atol=1e-12)
            err = max(err, float(np.abs(sol.y[:, -1] - info["state"]).max()))
            s = info["state"]  # per interval: RK4's own error, not the chaos of the whole run
        return err

    e4, e8 = worst(4), worst(8)
    assert e4 < 1e-6 and e8 < e4 / 10, (e4, e8)


def test_reward_is_one_upright_at_rest_and_zero_hanging_and_bounded():
    env = gym.make("dipc/DIPCBalance-v0").unwrapped
    up = np.array([0, 0, math.pi / 2, 0, 0, 0])
    env.reset(seed=0, options={"state": up})
    _, r, term, trunc, info = env.step(np.zeros(2))
    assert r == pytest.approx(1.0, abs=1e-9) and info["success"] and not (term or trunc)
    # full control costs a fifth: small_control = (4 + (1 - 1)) / 5
    env.reset(seed=0, options={"state": up})
    _, r, _, _, _ = env.step(np.ones(2))
    assert r < 0.8 + 1e-9
    sw = gym.make("dipc/DIPCSwingUp-v0").unwrapped
    sw.reset(seed=0, options={"state": [0, 0, -math.pi / 2, 0, 0, 0]})
    _, r, _, _, info = sw.step(np.zeros(2))
    assert r == pytest.approx(0.0, abs=1e-12) and not info["success"]
    rng = np.random.default_rng(0)
    sw.reset(seed=1, options={"start": "uniform"})
    for _ in range(300):
        _, r, term, trunc, _ = sw.step(rng.uniform(-1, 1, 2))
        assert 0.0 <= r <= 1.0
        if term or trunc:
            break


def test_leaving_the_rail_terminates_and_the_time_limit_truncates():
    env = gym.make("dipc/DIPCSwingUp-v0", duration=0.1).unwrapped
    env.reset(seed=0, options={"state": [0.45, 2.0, -math.pi / 2, 0, 0, 0]})
    k, term = 0, False
    while not term and k < 25:
        _, r, term, trunc, info = env.step(np.zeros(2))
        k += 1
    assert term and not trunc and abs(info["state"][0]) > 0.5 and r == 0.0
    assert 5 <= k <= 9   # 0.05 m at about 2 m/s: 25 ms, six or seven 4 ms steps
    env.reset(seed=0)
    flags = [env.step(np.zeros(2))[3] for _ in range(25)]
    assert flags == [False] * 24 + [True]
    assert env.dt == 1 / 250 and env.settings.max_steps == 25


def test_bad_settings_and_actions_get_one_clear_error():
    with pytest.raises(ConfigError, match="control_rate"):
        gym.make("dipc/DIPCSwingUp-v0", control_rate=-5)
    with pytest.raises(ConfigError, match="did you mean 'u_max'"):
        gym.make("dipc/DIPCSwingUp-v0", umax=3)
    with pytest.raises(ConfigError, match="u_max"):
        gym.make("dipc/DIPCSwingUp-v0", u_max=(1.0, math.inf))
    with pytest.raises(ConfigError, match="substeps"):
        gym.make("dipc/DIPCSwingUp-v0", control_rate=100, substeps=2)   # 5 ms RK4 steps
    with pytest.raises(ConfigError, match="num_envs"):
        gym.make_vec("dipc/DIPCSwingUp-v0", num_envs=0)
    with pytest.raises(ConfigError, match="threads"):
        gym.make_vec("dipc/DIPCSwingUp-v0", num_envs=2, threads=0)
    vec = gym.make_vec("dipc/DIPCSwingUp-v0", num_envs=2)
    vec.reset(seed=0)
    with pytest.raises(ConfigError, match="actions"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(ConfigError, match="actions"):
        vec.step(np.full((2, 2), np.inf))
    env = gym.make("dipc/DIPCSwingUp-v0").unwrapped
    with pytest.raises(ConfigError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="action"):
        env.step(np.zeros(3))
    with pytest.raises(ConfigError, match="action"):
        env.step([np.nan, 0.0])
    with pytest.raises(StateError, match="options.state"):
        env.reset(options={"state": [0.9, 0, 0, 0, 0, 0]})
    with pytest.raises(ConfigError, match="options.start"):
        env.reset(options={"start": "sideways"})


def test_without_gymnasium_the_import_error_names_the_extra():
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "try:\n    import dipc.envs\nexcept ImportError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env=_env(), timeout=120)
    assert out.stdout.strip() == "dipc.envs needs Gymnasium: pip install 'dipc[gym]'", out.stderr


def _env():
    import os

    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + e.get("PYTHONPATH", "")
    return e


def test_the_papers_controller_swings_up_and_balances_seeded_episodes():
    env = gym.make("dipc/DIPCSwingUp-v0")
    policy = dipc.envs.ControllerPolicy(env)
    assert "paper's swing-up controller" in policy.description
    for seed in (0, 1, 2):
        obs, _ = env.reset(seed=seed)
        ret, done = 0.0, False
        while not done:
            obs, r, term, trunc, info = env.step(policy(obs))
            ret += r
            done = term or trunc
        assert trunc and not term and info["success"], seed
        assert policy.mode == "balance"
        assert 0 < ret < env.unwrapped.settings.max_steps


def test_the_policy_in_the_env_is_the_controller_in_simulate():
    """The policy rebuilds the state from sin/cos; its run equals dipc.simulate's closed loop
    with the same controller settings, start, rate and limits (to rounding)."""
    env = gym.make("dipc/DIPCSwingUp-v0")
    policy = dipc.envs.ControllerPolicy(env)
    obs, _ = env.reset(seed=5)
    s0 = env.unwrapped.state
    states = [s0]
    for _ in range(500):                                  # 2 s: through the pump to the catch
        obs, _, _, _, info = env.step(policy(obs))
        states.append(info["state"])
    ctrl = dipc.envs.policy.default_controller(env.unwrapped)[0]
    cfg = dipc.SimConfig(control_rate=250.0, u1_max=22.3, u2_max=6.35)
    traj = dipc.simulate(dipc.PAPER, ctrl, s0, 2.0, cfg)
    np.testing.assert_allclose(np.array(states), traj.states, rtol=0, atol=1e-10)
