"""The head scenarios from Python: Pauli et al.'s law in numpy as an in-process TCP law,
and as the environment's actions, against the built-in projection_jacobian: both converge,
their first 19 increments equal within 1e-9, and they end within the goal's 0.5 px.

Not equal to the end, as the twist laws are: numpy's solve and Eigen's LDLT differ in the
last bit (1e-17 in C), and the arm carries that into its pose (1e-16 m by cycle 15); the
head's reaching move at cycles 17–18 amplifies it to 1e-6 m, and from there the episodes
part (C differs by 1e-4 by the end). Run twice, each law is bit for bit itself. The free
camera's kinematics amplify nothing, so the twist laws stay within 1e-9."""
import numpy as np

import servobench
from servobench.experts import projection_jacobian

CONFIG = {"scenario": "optical_axis", "episode": {"timeout_s": 20}}


def increments(record):
    return [np.asarray(c["tcp_step"]) for c in record["trace"] if c.get("tcp_step")]


def expect_the_same_episode(mine, builtin):
    assert mine["metrics"]["reason"] == builtin["metrics"]["reason"] == "converged"
    a, b = increments(mine), increments(builtin)
    assert abs(len(a) - len(b)) <= 5 and len(a) > 19
    for x, y in zip(a[:19], b[:19]):
        assert np.max(np.abs(x - y)) < 1e-9
    assert mine["metrics"]["final_feature_error_px"] < 0.5 and builtin["metrics"]["final_feature_error_px"] < 0.5


def test_a_python_tcp_law_equals_the_built_in_one():
    builtin = servobench.run({**CONFIG, "controller": {"name": "projection_jacobian"}})
    mine = servobench.run(CONFIG, law=projection_jacobian)
    assert mine["config"]["controller"]["name"] == "python"
    expect_the_same_episode(mine, builtin)


def test_the_head_scenarios_step_as_environments():
    env = servobench.make("optical_axis", episode={"timeout_s": 20})
    obs, info = env.reset()
    n = env.action_space.shape[0]
    assert obs["J_model"].shape == (obs["Q"].shape[0], n) and env.observation_space.contains(obs)
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(projection_jacobian(obs)["C"])
        done = terminated or truncated
    assert info["reason"] == "converged"
    builtin = servobench.run({**env.record()["config"], "controller": {"name": "projection_jacobian"}})
    expect_the_same_episode(env.record(), builtin)
    env.close()
