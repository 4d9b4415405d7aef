"""servobench.make (python/servobench/env.py): the contract gymnasium's check_env checks (a
seeded reset deterministic, observations in their space, the step signature, the action
not mutated), an episode driven from Python equal to the built-in law's, the record equal
to run()'s for the same actions, zero-copy images, bad actions as ValueError."""
import importlib

import numpy as np
import pytest

import servobench

from servobench.experts import point_ibvs
from test_module import stable


def test_the_contract_check_env_checks():
    env = servobench.make("free_camera", episode={"timeout_s": 1})
    assert env.action_space.shape == (6,) and env.action_space.dtype == np.float64
    first, info = env.reset(seed=3)
    again, info_again = env.reset(seed=3)
    for a, b in zip(first["images"] + (first["points"],), again["images"] + (again["points"],)):
        assert np.array_equal(a, b)
    assert np.array_equal(info["desired_points"], info_again["desired_points"])
    assert env.observation_space.contains(first)
    action = np.array([0.01, 0, 0, 0, 0, 0.02])
    kept = action.copy()
    result = env.step(action)
    assert np.array_equal(action, kept)   # not mutated
    assert len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert env.observation_space.contains(obs)
    assert isinstance(reward, float) and reward <= 0
    assert terminated is False and truncated is False and isinstance(info, dict)
    assert env.render().shape == (240, 320, 3)
    # to the timeout: truncated, with its reason
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        assert env.observation_space.contains(obs)
    assert truncated and not terminated and info["reason"] == "timeout"
    env.close()


def test_images_are_read_only_views_of_the_loops_frames():
    env = servobench.make("poster")
    obs, info = env.reset()
    image = obs["images"][0]
    # a view (it owns nothing), over BGR memory read backwards along the channels: no copy
    assert not image.flags.owndata and not image.flags.writeable
    assert image.strides == (320 * 3, 3, -1)
    assert type(image.base).__name__ == "PyCapsule"
    assert info["desired_images"][0].shape == (240, 320, 3)
    env.close()


def test_an_episode_driven_from_python_equals_the_built_in_laws():
    env = servobench.make("free_camera", depth="dense", episode={"timeout_s": 10})
    obs, info = env.reset(seed=1)
    twists = []
    terminated = truncated = False
    while not (terminated or truncated):
        twist = point_ibvs(obs, info)
        twists.append(twist)
        obs, reward, terminated, truncated, step_info = env.step(twist)
        info.update(step_info)
    builtin = servobench.run({**env.record()["config"], "controller": {"name": "point_ibvs", "depth": "truth"}})
    assert env.record()["metrics"]["reason"] == builtin["metrics"]["reason"] == "converged"
    assert len(twists) == len(builtin["trace"])
    for mine, theirs in zip(twists, builtin["trace"]):
        assert np.max(np.abs(mine - np.asarray(theirs["twist_E"]))) < 1e-9
    env.close()


def test_the_record_is_runs_for_the_same_actions():
    env = servobench.make("free_camera", episode={"timeout_s": 0.5})
    env.reset(seed=2)
    truncated = False
    while not truncated:
        truncated = env.step(np.full(6, 0.01))[3]
    mine = env.record()

    def same(obs):
        return np.full(6, 0.01)

    same.images = True
    theirs = servobench.run({**mine["config"], "controller": {**mine["config"]["controller"], "name": "python"}},
                            law=same)
    for record in (mine, theirs):
        record["config"]["controller"].pop("callable")
    assert stable(mine) == stable(theirs)


def test_a_bad_action_raises_naming_it_and_the_environment_goes_on():
    env = servobench.make("free_camera", episode={"perception": "ideal", "timeout_s": 1}, images=False)
    env.reset()
    with pytest.raises(ValueError, match=r"shape \(6,\), not \(5,\)"):
        env.step(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        env.step([0, 0, np.nan, 0, 0, 0])
    obs, reward, terminated, truncated, info = env.step(np.zeros(6))   # the episode goes on
    assert not (terminated or truncated)
    obs, info = env.reset(seed=5)
    assert env.observation_space.contains(obs)
    with pytest.raises(RuntimeError, match="in flight"):
        servobench.run({"scenario": "free_camera"})
    env.close()
    with pytest.raises(RuntimeError, match="reset\\(\\) first"):
        env.step(np.zeros(6))


def proportional(obs, info):
    """A plain law for the vector test: the twist that pulls the points' centroid to the
    desired one's (not a servo law of record, only deterministic)."""
    error = (obs["points"] - info["desired_points"]).mean(axis=(0, 1))
    return np.array([-2e-4 * error[0], -2e-4 * error[1], 0, 0, 0, 0])


@pytest.mark.parametrize("spin_s", [0.002, 0.0])
def test_a_vector_of_environments_runs_each_as_one_environment_would(spin_s):
    kwargs = {"episode": {"timeout_s": 0.4}, "start": {"sampled": True}}
    envs = servobench.vector(2, "free_camera", spin_s=spin_s, **kwargs)
    obs, infos = envs.reset(seed=11)
    assert obs["points"].shape == (2, 1, 4, 2) and obs["images"][0].shape == (2, 240, 320, 3)
    first_images = obs["images"][0].copy()   # a view of the shared frames: valid until the next step
    batched = [[obs["points"][i].copy()] for i in range(2)]
    ended = [False, False]
    while not all(ended):
        actions = np.stack([proportional({"points": obs["points"][i]}, infos[i]) for i in range(2)])
        obs, rewards, terminated, truncated, step_infos = envs.step(actions)
        for i in range(2):
            if not ended[i]:
                batched[i].append(obs["points"][i].copy())
                ended[i] = bool(terminated[i] or truncated[i])
    records = envs.records()
    envs.close()
    for i, seed in enumerate([11, 12]):
        env = servobench.make("free_camera", **kwargs)
        single_obs, info = env.reset(seed=seed)
        assert np.array_equal(first_images[i], single_obs["images"][0])
        alone = [single_obs["points"].copy()]
        done = False
        while not done:
            single_obs, reward, terminated, truncated, _ = env.step(proportional(single_obs, info))
            alone.append(single_obs["points"].copy())
            done = terminated or truncated
        assert len(alone) == len(batched[i])
        for a, b in zip(alone, batched[i]):
            assert np.array_equal(a, b)
        assert stable(env.record()) == stable(records[i])
        env.close()
    # the two seeds drew two starts
    assert not np.array_equal(batched[0][0], batched[1][0])


def test_a_vector_refuses_bad_actions_naming_the_environment_and_goes_on():
    envs = servobench.vector(2, "free_camera", episode={"timeout_s": 1})
    try:
        envs.reset(seed=1)
        with pytest.raises(ValueError, match="shape \\(2, 6\\)"):
            envs.step(np.zeros((2, 5)))
        actions = np.zeros((2, 6))
        actions[1, 3] = np.nan
        with pytest.raises(ValueError, match="environment 1's action is not finite"):
            envs.step(actions)
        obs, rewards, terminated, truncated, infos = envs.step(np.zeros((2, 6)))
        assert [info["cycle"] for info in infos] == [1, 1] and not terminated.any()
        assert not obs["images"][0].flags.writeable   # a view of the shared frames, as one env's
    finally:
        envs.close()


def test_a_vector_whose_worker_died_names_it():
    envs = servobench.vector(2, "free_camera", episode={"timeout_s": 1})
    try:
        envs.reset(seed=1)
        envs._processes[1].kill()
        envs._processes[1].join()
        with pytest.raises(RuntimeError, match="vector environment 1: its process ended \\(exit code -9\\)"):
            envs.step(np.zeros((2, 6)))
    finally:
        envs.close()


def test_a_vector_hands_back_infos_too_large_for_shared_memory_down_the_pipe(monkeypatch):
    # room for no info at all: every step's goes down the pipe, and the episode is the same
    monkeypatch.setattr(importlib.import_module("servobench.vector"), "_INFO_BYTES", 8)
    kwargs = {"episode": {"timeout_s": 0.2}, "depth": "dense"}
    envs = servobench.vector(1, "free_camera", **kwargs)
    env = servobench.make("free_camera", **kwargs)
    try:
        envs.reset(seed=3)
        env.reset(seed=3)
        while True:
            _, rewards, terminated, truncated, infos = envs.step(np.zeros((1, 6)))
            _, reward, single_terminated, single_truncated, info = env.step(np.zeros(6))
            assert rewards[0] == reward and infos[0].keys() == info.keys()
            if "true_points_E" in info:
                assert np.array_equal(infos[0]["true_points_E"], info["true_points_E"])
            if single_terminated or single_truncated:
                assert terminated[0] == single_terminated and truncated[0] == single_truncated
                assert infos[0] == info   # the reason
                break
    finally:
        envs.close()
        env.close()


@pytest.mark.parametrize("spin_s", [-1, 2, float("nan"), "0.001", None])
def test_a_vector_refuses_a_spin_that_is_not_seconds_from_0_to_1(spin_s):
    with pytest.raises(ValueError, match="spin_s is .*, a number of seconds from 0 to 1"):
        servobench.vector(2, "free_camera", spin_s=spin_s)


def test_a_vector_of_head_scenarios_takes_their_increments():
    # optical_axis's action is Pauli's increment C (its size the task's), not a twist
    envs = servobench.vector(2, "optical_axis", episode={"timeout_s": 20})
    try:
        obs, infos = envs.reset(seed=1)
        size = envs.single_action_space.shape[0]
        assert obs["Sv"].shape == (2, size) and obs["J_model"].shape[0] == 2
        obs, rewards, terminated, truncated, infos = envs.step(np.zeros((2, size)))
        assert obs["Q"].shape[0] == 2 and np.all(np.isfinite(rewards))
    finally:
        envs.close()
