"""The Gymnasium environments (aerostat_ros.gym): the API as Gymnasium checks it, determinism, the vector
environment against single ones, the physics against the simulation engine's, the reward, the episode's ends, the
options, the picture, the baselines and the evaluation suite, and every kind of bad input."""

import math
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import aerostat_ros.gym  # noqa: F401 - registers the environments
from aerostat_ros.gym import evaluation
from aerostat_ros.gym.baselines import LqrPolicy
from aerostat_ros.gym.batch import observation_names
from aerostat_ros.gym.envs import AerostatEnv, AerostatVectorEnv
from aerostat_ros.gym.kernels import OBS_TARGET_VELOCITY
from aerostat_ros.model import kernel
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import LX, POSITION, X_N, Y_E, Z_D
from aerostat_ros.model.wind import WindConfig
from aerostat_ros.sim.engine import SimEngine

CALM = dict(wind_speed_mps=(0.0, 0.0), turbulence_sigma_mps=(0.0, 0.0), start_offset_m=(0.0, 0.0),
            start_heading=False)
IDS = ("AerostatStationKeeping-v0", "AerostatPathFollowing-v0")


def run(env, actions):
    """(obs, reward, terminated, truncated) of each step under the given actions."""
    out = []
    for a in actions:
        obs, r, te, tr, _ = env.step(a)
        out.append((obs.copy(), r, te, tr))
    return out


# --- the API ----------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("action_mode", ["wrench", "wrench6", "thrusters"])
def test_gymnasiums_checker_passes_without_a_warning(env_id, action_mode):
    env = gymnasium.make(env_id, action_mode=action_mode, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False)
    assert [str(w.message) for w in caught] == []
    n_act = {"wrench": 4, "wrench6": 6, "thrusters": 8}[action_mode]
    assert env.action_space.shape == (n_act,) and env.observation_space.shape == (22 + n_act,)
    assert len(observation_names(env.unwrapped.config)) == 22 + n_act


def test_the_wind_observation_adds_three_components():
    env = gymnasium.make(IDS[0], wind_observation=True, randomization=dict(CALM, wind_speed_mps=(4.0, 4.0)))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (29,)
    # the wind in the body frame, per 10 m/s: 4 m/s at rest, heading north, so its norm is 0.4
    assert math.isclose(float(np.linalg.norm(obs[-3:])), 0.4, rel_tol=1e-5)


def test_reset_with_a_seed_is_deterministic_and_seeds_differ():
    env = gymnasium.make(IDS[0])
    actions = np.random.default_rng(1).uniform(-1, 1, (40, 4)).astype(np.float32)
    first = (env.reset(seed=7)[0].copy(), run(env, actions))
    second = (env.reset(seed=7)[0].copy(), run(env, actions))
    assert np.array_equal(first[0], second[0])
    assert all(np.array_equal(a[0], b[0]) and a[1] == b[1] for a, b in zip(first[1], second[1]))
    other = env.reset(seed=8)[0]
    assert not np.array_equal(first[0], other)          # the failing case: another seed, another episode


def test_the_control_step_is_a_parameter():
    env = gymnasium.make(IDS[0], control_rate_hz=5.0, physics_rate_hz=100.0)
    env.reset(seed=0)
    infos = [env.step(np.zeros(4, dtype=np.float32))[4] for _ in range(3)]
    assert [round(i["t_s"], 9) for i in infos] == [0.2, 0.4, 0.6]
    with pytest.raises(ValueError, match="whole multiple"):
        gymnasium.make(IDS[0], control_rate_hz=3.0, physics_rate_hz=200.0)


# --- the vector environment ---------------------------------------------------------------------------------------

def vector_against_singles(seeds_vector, seeds_single, steps=45, **kwargs):
    """Step a vector env and one single env per seed with the same actions (the single ones reset, unseeded, when
    their episode ends: the vector's autoreset); True when every obs, reward and end flag is bit for bit equal."""
    n = len(seeds_single)
    vec = gymnasium.make_vec(IDS[0], num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    singles = [AerostatEnv(**kwargs) for _ in range(n)]
    obs_v, _ = vec.reset(seed=seeds_vector)
    obs_s = [env.reset(seed=s)[0] for env, s in zip(singles, seeds_single)]
    same = np.array_equal(obs_v, np.stack(obs_s))
    ended = [False] * n
    actions = np.random.default_rng(3).uniform(-1, 1, (steps, n, 4))
    resets = 0
    for a in actions:
        obs_v, r_v, te_v, tr_v, _ = vec.step(a)
        for j, env in enumerate(singles):
            if ended[j]:                                     # the vector resets it now: so does the single one
                o, r, te, tr = env.reset()[0], 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, _ = env.step(a[j])
            ended[j] = te or tr
            same &= np.array_equal(o, obs_v[j]) and r == r_v[j] and te == te_v[j] and tr == tr_v[j]
    return same, resets


def test_the_vector_environment_gives_exactly_the_single_environments_trajectories():
    # 2 s episodes (20 steps) and a fence that some flights cross: autoresets after truncation and termination
    kwargs = dict(episode_s=2.0, fence_m=21.0, randomization=dict(start_offset_m=(15.0, 20.0)))
    same, resets = vector_against_singles(10, [10, 11, 12, 13], **kwargs)
    assert same and resets >= 8
    # the failing case: the singles seeded one off
    same, _ = vector_against_singles(10, [11, 12, 13, 14], **kwargs)
    assert not same


def test_vector_reset_takes_a_list_of_seeds_and_autoresets_on_the_next_step():
    vec = AerostatVectorEnv(num_envs=3, episode_s=0.3)
    assert vec.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    obs, _ = vec.reset(seed=[5, None, 7])
    single = AerostatEnv(episode_s=0.3)
    assert np.array_equal(obs[0], single.reset(seed=5)[0]) and np.array_equal(obs[2], single.reset(seed=7)[0])
    zero = np.zeros((3, 4))
    for _ in range(2):
        _, _, _, truncated, _ = vec.step(zero)
        assert not truncated.any()
    _, _, _, truncated, info = vec.step(zero)
    assert truncated.all() and np.allclose(info["t_s"], 0.3)
    _, reward, terminated, truncated, info = vec.step(zero)      # the autoreset step
    assert (reward == 0).all() and not terminated.any() and not truncated.any() and (info["t_s"] == 0).all()


def test_same_step_autoreset_returns_the_next_episode_at_once():
    same = AerostatVectorEnv(num_envs=2, episode_s=0.2, autoreset_mode="SameStep")
    nxt = AerostatVectorEnv(num_envs=2, episode_s=0.2)
    assert same.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.SAME_STEP
    same.reset(seed=3)
    nxt.reset(seed=3)
    zero = np.zeros((2, 4))
    same.step(zero)
    nxt.step(zero)
    obs, reward, _, truncated, info = same.step(zero)
    last, reward_n, _, truncated_n, _ = nxt.step(zero)
    assert truncated.all() and truncated_n.all() and np.array_equal(reward, reward_n)
    assert np.array_equal(np.stack(info["final_obs"]), last) and info["_final_obs"].all()
    first, *_ = nxt.step(zero)                                    # the next-step reset
    assert np.array_equal(obs, first) and not np.array_equal(obs, last)
    with pytest.raises(ValueError, match="autoreset_mode"):
        AerostatVectorEnv(num_envs=2, autoreset_mode="Disabled")


# --- the physics is the engine's ---------------------------------------------------------------------------------

def engine_flight(actions, wind_ned):
    """The same thruster commands flown by the simulation engine (armed, its watchdog off)."""
    params = preset("demo_15m")
    engine = SimEngine(params, 200.0, command_timeout_s=1e9, start_armed=True,
                       wind=WindConfig(mean_ned_mps=tuple(wind_ned)))
    states = []
    for a in actions:
        thrust = (a[:4] + 1.0) * 0.5 * params.thrust_max_n
        engine.command(engine.joint_names, (a[4:] * math.pi).tolist(), thrust.tolist())
        engine.step(20)
        states.append(engine.x.copy())
    return np.array(states)


def test_a_flight_is_the_simulation_engines_flight():
    env = AerostatEnv(action_mode="thrusters", randomization=dict(CALM, wind_speed_mps=(2.0, 2.0)))
    env.reset(seed=4)
    flight = 0
    wind = env.batch.wind_mean[flight].copy()
    rng = np.random.default_rng(0)
    actions = np.repeat(rng.uniform(-0.6, 0.6, (10, 8)), 10, axis=0)    # a new command every second
    actions[:, :4] = np.clip(actions[:, :4] - 0.5, -1, 1)                # thrusts of 0..40 N
    states = []
    for a in actions:
        env.step(a)
        states.append(env.batch.x[flight].copy())
    states = np.array(states)
    assert np.abs(states[-1, [X_N, Y_E, Z_D]]).max() > 0.5            # it flew somewhere
    assert np.allclose(states, engine_flight(actions, wind), rtol=0, atol=1e-9)
    # the failing case: the engine in another wind is somewhere else
    assert np.abs(states - engine_flight(actions, wind + [0.5, 0.0, 0.0])).max() > 1e-2


# --- reward, power and the episode's ends ------------------------------------------------------------------------

def test_the_reward_is_one_inside_and_half_the_cliff_one_half_life_outside():
    env = AerostatEnv(randomization=dict(CALM, start_offset_m=(3.0, 3.0)))
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(4))
    assert info["distance_m"] < 10.0 and reward == 1.0 and info["power_w"] == 0.0
    env = AerostatEnv(randomization=dict(CALM, start_offset_m=(35.0, 35.0)))       # radius 10 + half-life 25
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(4))
    assert abs(info["distance_m"] - 35.0) < 0.05
    assert reward == pytest.approx(0.4 * 2.0 ** (-(info["distance_m"] - 10.0) / 25.0)) and 0.19 < reward < 0.21


def test_the_power_is_the_thrusters_electrical_power_and_costs_reward():
    env = AerostatEnv(action_mode="thrusters", randomization=CALM, fence_m=1e5)
    env.reset(seed=0)
    spin = np.r_[np.ones(4), np.full(4, 0.5)]            # all four at 100 N, tangential: a yaw moment, no inflow
    for _ in range(30):                                  # 3 s: the 0.2 s lag has settled
        _, reward, _, _, info = env.step(spin)
    # 100 N on the default 4 m disc at sea level: T^1.5 / sqrt(2 rho A) = 180.3 W ideal, over the propeller's,
    # motor's and ESC's 0.7 x 0.9 x 0.97: 295 W, four of them; the most the power term counts
    assert info["power_w"] == pytest.approx(4 * 295.0, rel=2e-3)
    assert reward == pytest.approx((1.0 if info["distance_m"] <= 10 else
                                    0.4 * 2 ** (-(info["distance_m"] - 10) / 25)) - 0.1, abs=1e-4)
    # the failing case: pushing up, the hull climbs and the air coming into the discs costs more (momentum theory)
    env.reset(seed=0)
    for _ in range(30):
        _, _, _, _, climbing = env.step(np.r_[np.ones(4), np.zeros(4)])
    assert climbing["power_w"] > 1.05 * info["power_w"]


def test_an_episode_ends_at_the_fence_at_a_fault_and_at_the_time_limit():
    env = AerostatEnv(fence_m=15.0, randomization=dict(CALM, start_offset_m=(20.0, 20.0)))
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(np.zeros(4))
    assert terminated and not truncated and info["fault"] == "" and reward < -99.0
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(4))
    env = AerostatEnv(randomization=CALM)
    env.reset(seed=0)
    env.batch.x[0, LX] = 0.999 * env.batch.base.sling_length_m           # the sling all but horizontal
    _, _, terminated, _, info = env.step(np.zeros(4))
    assert terminated and info["fault"] == "sling horizontal"
    env = AerostatEnv(episode_s=1.0, randomization=CALM)
    env.reset(seed=0)
    ends = [env.step(np.zeros(4))[2:4] for _ in range(10)]
    assert ends[:-1] == [(False, False)] * 9 and ends[-1] == (False, True)


def test_path_following_moves_its_target_at_the_path_speed():
    env = gymnasium.make(IDS[1], randomization=CALM, path_speed_mps=1.5)
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        obs, _, _, _, info = env.step(np.zeros(4, dtype=np.float32))
    target_velocity = obs[OBS_TARGET_VELOCITY:OBS_TARGET_VELOCITY + 3]
    assert np.linalg.norm(target_velocity) * 2.0 == pytest.approx(1.5, rel=1e-4)      # per 2 m/s
    assert info["distance_m"] == pytest.approx(7.5, abs=0.3)                     # 5 s along its first leg
    station = gymnasium.make(IDS[0], randomization=CALM)
    obs, _ = station.reset(seed=0)
    assert not obs[OBS_TARGET_VELOCITY:OBS_TARGET_VELOCITY + 3].any()


# --- options and randomisation -----------------------------------------------------------------------------------

def test_each_episode_draws_its_conditions_from_the_ranges():
    env = AerostatEnv(randomization=dict(mass_ratio=(0.5, 1.0), wind_speed_mps=(2.0, 4.0),
                                         turbulence_sigma_mps=(0.2, 0.4)))
    drawn = []
    for seed in range(6):
        env.reset(seed=seed)
        drawn.append(env.batch.drawn[0])
        prm = env.batch.prm[0]
        assert prm[kernel.P_ML] / prm[kernel.P_MB] == pytest.approx(drawn[-1]["mass_ratio"])
    assert all(0.5 <= d["mass_ratio"] <= 1.0 and 2.0 <= d["wind_speed_mps"] <= 4.0
               and 0.2 <= d["turbulence_sigma_mps"] <= 0.4 for d in drawn)
    assert len({d["wind_speed_mps"] for d in drawn}) == 6
    _, info = env.reset(seed=0, options={"randomization": {"wind_speed_mps": (6.0, 6.0)}})
    assert info["conditions"]["wind_speed_mps"] == 6.0


def test_the_turbulence_has_its_intensity():
    env = AerostatVectorEnv(num_envs=64, randomization=dict(CALM, turbulence_sigma_mps=(1.0, 1.0),
                                                            turbulence_scale_m=(200.0, 200.0)))
    env.reset(seed=0)
    samples = [env.batch.turb_now.copy()]
    for _ in range(20):
        env.step(np.zeros((64, 4)))
        samples.append(env.batch.turb_now.copy())
    # the filters start stationary: over 64 flights x 21 samples the spread is the intensity, averaged over the
    # 15 m hull a little below it
    sigma = np.stack(samples).reshape(-1, 3).std(axis=0)
    assert np.all((0.7 < sigma) & (sigma < 1.15)), sigma
    calm = AerostatVectorEnv(num_envs=4, randomization=CALM)
    calm.reset(seed=0)
    calm.step(np.zeros((4, 4)))
    assert not calm.batch.turb_now.any()                 # the failing case: none asked, none there


# --- the estimate ---------------------------------------------------------------------------------------------

def test_on_the_estimate_the_observation_is_the_estimators_and_the_lqr_holds_on_it():
    env = AerostatEnv(observe="estimate", action_mode="wrench6",
                      randomization=dict(CALM, wind_speed_mps=(1.0, 1.0), start_offset_m=(5.0, 5.0)))
    obs, _ = env.reset(seed=2)
    policy = LqrPolicy(env.config, 1)
    policy.reset(np.ones(1, dtype=bool))
    errors, distances = [], []
    for _ in range(300):
        obs, _, terminated, _, info = env.step(policy(obs[None])[0])
        errors.append(np.abs(env.batch.x_obs[0, POSITION] - env.batch.x[0, POSITION]).max())
        distances.append(info["distance_m"])
        assert not terminated
    # an estimate: not the truth, and within the receiver's error (a Gauss-Markov 1.6 m per axis, 60 s)
    assert 0.05 < np.median(errors) < 8.0
    assert np.mean(np.array(distances[100:]) < 10.0) > 0.9
    with pytest.raises(ValueError, match="wind_observation"):
        AerostatEnv(observe="estimate", wind_observation=True)


def test_the_picture_is_the_scene_renderers():
    env = gymnasium.make(IDS[0], render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.full(4, 0.5, dtype=np.float32))
    frame = env.render()
    assert frame.shape == (360, 480, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 50           # a drawing, not a blank
    with pytest.warns(UserWarning, match="render_mode"):
        assert gymnasium.make(IDS[0]).unwrapped.render() is None


# --- bad input ----------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("action, match", [
    ([math.nan, 0, 0, 0], "non-finite"), ([0, math.inf, 0, 0], "non-finite"), ([0, 0, -math.inf, 0], "non-finite"),
    ([1.5, 0, 0, 0], "outside"), ([0, 0, 0, -1e300], "outside"), ([0, 0, 0], "shape"), ([[0, 0, 0, 0]] * 2, "shape"),
    ("fast", "numbers"), (None, "real numbers"), ([1j, 0, 0, 0], "real numbers"), ([True, False, True, False],
                                                                                 "real numbers"),
    (["0", "0", "0", "0"], "real numbers"), ([1.0000001, 0, 0, 0], "1.0000001 is outside"),
])
def test_a_bad_action_is_refused_and_never_reaches_the_physics(action, match):
    env = AerostatEnv()
    env.reset(seed=0)
    before = (env.batch.x.copy(), env.batch.t_s.copy(), env.batch.cmd_thrust.copy())
    with pytest.raises(ValueError, match=match):
        env.step(action)
    assert all(np.array_equal(a, b) for a, b in zip(before, (env.batch.x, env.batch.t_s, env.batch.cmd_thrust)))
    env.step(np.zeros(4))                                # and it goes on
    assert env.batch.t_s[0] > before[1][0]


def test_a_refused_first_reset_leaves_the_made_environment_usable():
    env = gymnasium.make(IDS[0])
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    env.reset(seed=0)
    _, reward, _, _, _ = env.step(np.zeros(4, dtype=np.float32))      # Gymnasium's passive checker broke this
    assert math.isfinite(reward)


def test_a_bad_action_in_one_sub_environment_steps_none():
    vec = AerostatVectorEnv(num_envs=3)
    vec.reset(seed=0)
    before = vec.batch.x.copy()
    actions = np.zeros((3, 4))
    actions[1, 2] = math.nan
    with pytest.raises(ValueError, match="environment 1"):
        vec.step(actions)
    assert np.array_equal(before, vec.batch.x)


@pytest.mark.parametrize("seed, error", [("3", TypeError), (1.5, TypeError), (True, TypeError), (-1, ValueError),
                                         ([1, 2], TypeError)])
def test_a_bad_seed_is_refused(seed, error):
    with pytest.raises(error, match="seed"):
        AerostatEnv().reset(seed=seed)


@pytest.mark.parametrize("options, match", [
    ({"wind": 3}, "unknown reset option"), ({"randomization": {"gusts": 1}}, "unknown randomization"),
    ({"randomization": {"wind_speed_mps": (5.0, 2.0)}}, "low <= high"),
    ({"randomization": {"wind_speed_mps": (0.0, math.nan)}}, "wind_speed_mps"),
    ({"randomization": {"turbulence_sigma_mps": (-1.0, 0.0)}}, "turbulence_sigma_mps"),
    ({"randomization": {"start_offset_m": (0.0, 1e9)}}, "start_offset_m"),
    ({"randomization": {"mass_ratio": (0.0, 1.0)}}, "mass_ratio"),
    ({"randomization": {"mass_ratio": "heavy"}}, "mass_ratio"),
    ({"randomization": {"start_heading": 1}}, "start_heading"),
    ({"randomization": 3}, "randomization"), ("all", "dict"),
])
def test_unknown_options_and_out_of_range_randomisation_are_refused(options, match):
    env = AerostatEnv()
    env.reset(seed=0)
    before = env.config
    with pytest.raises((ValueError, TypeError), match=match):
        env.reset(seed=0, options=options)
    assert env.config is before


@pytest.mark.parametrize("kwargs, match", [
    (dict(radius=3), "unknown option"), (dict(action_mode="joystick"), "action_mode"),
    (dict(episode_s=-1.0), "episode_s"), (dict(episode_s=math.inf), "episode_s"), (dict(power_weight="lots"),
                                                                                     "power_weight"),
    (dict(fence_m=5.0), "fence_m"), (dict(preset="zeppelin"), "preset"),
    (dict(randomization=dict(wind_speed_mps=(0.0, 80.0))), "wind_speed_mps"),
])
def test_bad_environment_options_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gymnasium.make(IDS[0], **kwargs)


def test_bad_vector_arguments_are_refused():
    for n in (0, -2, 2.5, True):
        with pytest.raises(ValueError, match="num_envs"):
            AerostatVectorEnv(num_envs=n)
    vec = AerostatVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="2 entries"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((2, 4)))


# --- baselines and the evaluation suite ---------------------------------------------------------------------------

def test_the_lqr_baseline_keeps_station_where_zero_thrust_drifts_and_random_does_worse():
    config = evaluation.suite_config("light", action_mode="wrench6", episode_s=120.0)
    lqr = evaluation.run_episodes(("lqr", config, [0, 1]))
    zero = evaluation.run_episodes(("zero", evaluation.suite_config("light", episode_s=120.0), [0, 1]))
    rand = evaluation.run_episodes(("random", evaluation.suite_config("light", episode_s=120.0), [0, 1]))
    assert all(s.twr50 == 1.0 and s.twr10 > 0.7 and not (s.fault or s.fence) for s in lqr)   # from 20 m off
    assert all(s.twr10 < 0.3 and s.mean_power_w == 0.0 for s in zero)
    assert all(s.mean_power_w > 300.0 for s in rand) and max(s.twr10 for s in rand) < 0.3
    # the failing case: an LQR told the target is the other way round flies off
    away = evaluation.run_episodes(("evaluation_helpers:MirroredLqr", config, [0, 1]))
    assert all(s.twr10 < 0.4 for s in away) and np.mean([s.twr50 for s in away]) < 0.6


def test_a_suite_is_seeded_and_its_scores_repeat():
    a = evaluation.evaluate("lqr", "small", "calm", episode_s=3.0, chunk=16)
    b = evaluation.evaluate("lqr", "small", "calm", episode_s=3.0, chunk=5)       # cut differently
    small = 16
    assert len(a.episodes) == small and [s.seed for s in a.episodes] == list(range(small))
    assert a.episodes == b.episodes
    c = evaluation.evaluate("zero", "small", "calm", episode_s=3.0, chunk=16)
    assert c.mean_power_w == 0.0 and c.episodes != a.episodes


@pytest.mark.parametrize("spec, match", [("nowhere:policy", "cannot be imported"), ("math:nothing", "no callable"),
                                         ("lqr2", "MODULE:CALLABLE"), (":x", "MODULE:CALLABLE")])
def test_a_policy_that_cannot_be_found_is_refused(spec, match):
    with pytest.raises(ValueError, match=match):
        evaluation.evaluate(spec, "small", "calm", episode_s=1.0)


def test_a_policy_of_the_wrong_action_mode_is_refused():
    with pytest.raises(ValueError, match="wrench6"):
        evaluation.evaluate("lqr", "small", "calm", episode_s=1.0, action_mode="wrench")
    with pytest.raises(ValueError, match="outside"):
        evaluation.evaluate("evaluation_helpers:too_big", "small", "calm", episode_s=1.0)


@pytest.mark.slow
@pytest.mark.parametrize("executor", ["process", "dask"])
def test_rl_eval_runs_the_baselines_on_the_process_pool_and_dask(executor, tmp_path, capsys):
    from aerostat_ros.cli.study import main

    code = main(["rl-eval", "--baselines", "--regime", "calm", "light", "--episode-s", "20", "--workers", "2",
                 "--executor", executor, "--out", str(tmp_path), "--no-progress"])
    assert code == 0
    out = capsys.readouterr().out
    assert "lqr" in out and "random" in out
    rows = (tmp_path / "rl_eval.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * 2
    assert len((tmp_path / "rl_eval_episodes.csv").read_text().splitlines()) == 1 + 3 * 2 * 16
    assert (tmp_path / "rl_eval.png").stat().st_size > 10_000


@pytest.mark.parametrize("argv, match", [
    (["rl-eval"], "--policy"), (["rl-eval", "--baselines", "--regime", "gale"], "unknown wind regime"),
    (["rl-eval", "--policy", "nowhere:p"], "cannot be imported"), (["rl-eval", "--baselines", "--chunk", "0"],
                                                                   "--chunk"),
    (["rl-eval", "--baselines", "--episode-s", "-3"], "positive"),
])
def test_rl_eval_refuses_a_bad_command_line_in_one_line(argv, match, capsys, tmp_path):
    from aerostat_ros.cli.study import main

    assert main(argv + ["--out", str(tmp_path), "--executor", "serial", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1


# --- energy (docs/energy.md, docs/gym.md) --------------------------------------------------------------------------

def energy_env(delay_h, **energy_params):
    """A calm station-keeping flight with the energy models, starting delay_h after 2026-03-20T00:00Z (local solar
    noon at the default home is near 3.9 h)."""
    return AerostatEnv(energy=True, energy_observation=True, fence_m=1e5, energy_params=energy_params,
                       randomization=dict(CALM, start_delay_h=(delay_h, delay_h)))


@pytest.mark.parametrize("delay_h, day", [(3.9, True), (16.0, False)])
def test_the_energy_observation_is_the_charge_the_time_of_day_and_the_sun(delay_h, day):
    from aerostat_ros.energy.clock import start_time_unix_s
    from aerostat_ros.energy.sun import solar_position
    from aerostat_ros.gym.batch import ENERGY_OBSERVATION

    env = energy_env(delay_h)
    names = observation_names(env.config)
    assert names[-6:] == ENERGY_OBSERVATION and env.observation_space.shape == (26 + 6,)
    obs, info = env.reset(seed=0)
    soc, sin_t, cos_t, sun = obs[-6], obs[-5], obs[-4], obs[-3:]
    assert soc == pytest.approx(0.8, abs=1e-4) and info["state_of_charge"] == pytest.approx(soc, abs=1e-6)
    # the local mean solar time: noon at (0, -1), midnight at (0, 1)
    local_h = (delay_h + 121.433 / 15.0) % 24.0
    assert sin_t == pytest.approx(math.sin(2 * math.pi * local_h / 24), abs=1e-5)
    assert cos_t == pytest.approx(math.cos(2 * math.pi * local_h / 24), abs=1e-5)
    # the hull level and heading north: the sun's elevation is -sun_z (FRD), SPA's at home then
    elevation, _, _ = solar_position(start_time_unix_s("2026-03-20T00:00:00Z") + 3600 * delay_h, 31.025, 121.433,
                                     0.0, 101325.0, 288.15)
    assert math.degrees(math.asin(-sun[2])) == pytest.approx(float(elevation[0]), abs=0.01)
    assert (info["solar_w"] > 1000.0) == day and (float(elevation[0]) > 0.0) == day


def test_an_empty_battery_ends_the_episode_and_a_sunlit_one_does_not():
    small = dict(battery_capacity_wh=5.0, battery_initial_soc=0.05, battery_reserve_soc=0.0)
    env = energy_env(16.0, **small)                       # night: the hotel load drains the battery
    env.reset(seed=0)
    for k in range(2000):
        _, reward, terminated, truncated, info = env.step(np.zeros(4))
        if terminated or truncated:
            break
    assert terminated and info["fault"] == "battery empty" and info["state_of_charge"] == 0.0
    assert reward == pytest.approx(1.0 - 100.0, abs=1e-6) and 20.0 < info["t_s"] < 200.0      # at the station
    # the failing case: the same battery at noon charges
    env = energy_env(3.9, **small)
    env.reset(seed=0)
    for _ in range(int(info["t_s"] * 10) + 10):
        _, _, terminated, _, noon = env.step(np.zeros(4))
        assert not terminated
    assert noon["state_of_charge"] > 0.05 and noon["fault"] == ""


def test_the_energy_left_limits_the_thrust():
    up = np.array([0.0, 0.0, -1.0, 0.0])                  # all four pushing up, full
    # at night at the reserve: the battery keeps the hotel loads, the thrusters get nothing
    env = energy_env(16.0, battery_initial_soc=0.1, battery_reserve_soc=0.2)
    env.reset(seed=0)
    for _ in range(20):
        _, _, _, _, info = env.step(up)
    assert info["power_w"] == 0.0 and np.all(env.batch.thrust == 0.0)
    # the failing case: above the reserve the thrusters draw their full power
    env = energy_env(16.0, battery_initial_soc=0.9, battery_reserve_soc=0.2)
    env.reset(seed=0)
    for _ in range(20):
        _, _, _, _, info = env.step(up)
    assert info["power_w"] > 1000.0 and env.batch.thrust.max() > 99.0


def test_with_energy_the_vector_environment_still_gives_the_single_environments_trajectories():
    kwargs = dict(episode_s=2.0, fence_m=21.0, energy=True, energy_observation=True,
                  energy_params=dict(battery_capacity_wh=2.0, battery_initial_soc=0.3),
                  randomization=dict(start_offset_m=(15.0, 20.0)))
    same, resets = vector_against_singles(10, [10, 11, 12, 13], **kwargs)
    assert same and resets >= 8
    same, _ = vector_against_singles(10, [11, 12, 13, 14], **kwargs)
    assert not same


@pytest.mark.parametrize("kwargs, match", [
    (dict(energy="yes"), "energy must be True or False"),
    (dict(energy_observation=True), "goes with energy=True"),
    (dict(energy=True, energy_params=dict(batery_capacity_wh=1.0)), "unknown energy parameter"),
    (dict(energy=True, energy_params=dict(battery_capacity_wh=math.nan)), "battery_capacity_wh"),
    (dict(energy=True, energy_params=dict(battery_capacity_wh=0.0)), "battery_capacity_wh"),
    (dict(energy=True, energy_params=dict(motor_efficiency=0.0)), "motor_efficiency"),
    (dict(energy=True, energy_params=dict(mppt_efficiency=1.5)), "mppt_efficiency"),
    (dict(energy=True, energy_params=dict(battery_ocv_cell_v=[3.0, 4.0, 3.5, 4.1, 4.0, 4.2, 4.2, 4.2, 4.2, 4.2,
                                                                4.2, 4.3])), "rise"),
    (dict(energy=True, energy_params=dict(start_time_utc="20 March 2026")), "ISO 8601"),
    (dict(energy=True, energy_params=dict(hotel_day_w=-5.0)), "hotel_day_w"),
    (dict(energy=True, energy_params="big"), "energy_params must be a dict"),
    (dict(energy=True, randomization=dict(start_delay_h=(-1.0, 2.0))), "start_delay_h"),
    (dict(home_lat_deg=95.0), "home_lat_deg"),
])
def test_bad_energy_options_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AerostatEnv(**kwargs)


FORK_AFTER_USE = """
import os
import sys
import numpy as np, gymnasium
import aerostat_ros.gym  # noqa: F401
from aerostat_ros.gym.envs import AerostatVectorEnv
env = gymnasium.make("AerostatStationKeeping-v0")
env.reset(seed=0)
env.step(np.zeros(4, dtype=np.float32))
vec = AerostatVectorEnv(num_envs=2)                      # the parallel kernels' threads started in the parent
vec.reset(seed=0)
vec.step(np.zeros((2, 4)))
if sys.argv[1] == "gymnasium":
    for mode, kwargs in (("sync", {}), ("async", {"context": "fork"})):
        forked = gymnasium.make_vec("AerostatStationKeeping-v0", num_envs=2, vectorization_mode=mode,
                                    vector_kwargs=kwargs)
        forked.reset(seed=0)
        forked.step(np.zeros((2, 4), dtype=np.float32))
        forked.close()
    print("stepped both")
else:                                                    # a forked child that starts threads of its own
    pid = os.fork()
    if pid == 0:
        child = AerostatVectorEnv(num_envs=2)
        child.reset(seed=1)
        child.step(np.zeros((2, 4)))
        os._exit(0)
    _, status = os.waitpid(pid, 0)
    print("child", os.waitstatus_to_exitcode(status))
"""


@pytest.mark.slow
def test_forked_vector_environments_step_after_the_parent_has_used_the_environments():
    import subprocess
    import sys

    # Gymnasium's AsyncVectorEnv forks one single environment a child: its kernels are the serial twins, which
    # start no OpenMP threads in the child
    done = subprocess.run([sys.executable, "-c", FORK_AFTER_USE, "gymnasium"], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0 and "stepped both" in done.stdout, done.stderr[-2000:]
    # the failing case, and the limit docs/gym.md states: a forked child that runs the parallel kernels itself
    # (a native vector environment) is killed by GNU OpenMP
    done = subprocess.run([sys.executable, "-c", FORK_AFTER_USE, "child"], capture_output=True, text=True,
                          timeout=300)
    assert "child 0" not in done.stdout and "fork() called from a process already using GNU OpenMP" in done.stderr
