"""With gymnasium importable, servobench.env subclasses gymnasium.Env, builds its spaces
from gymnasium.spaces and registers an id for every scenario (python/servobench/env.py).

Debian 12 ships no gymnasium and PyPI is out of reach here, so this runs the module against
a stand-in package of gymnasium 1.x's names (Env, spaces.Box/Tuple/Dict, register) in a
fresh interpreter: it checks the branch taken with gymnasium there, not gymnasium itself.
"""
import json
import os
import subprocess
import sys
import textwrap

import servobench

STAND_IN = {
    "__init__.py": """
        from . import spaces
        registry = {}

        class Env:
            pass

        def register(id, entry_point, kwargs=None):
            if id in registry:
                raise ValueError(f"{id} registered twice")
            registry[id] = (entry_point, dict(kwargs or {}))

        def make(id, **kwargs):
            entry_point, defaults = registry[id]
            return entry_point(**{**defaults, **kwargs})
    """,
    "spaces.py": """
        import numpy as np

        class Box:
            def __init__(self, low, high, shape=None, dtype=np.float32):
                self.shape, self.dtype = tuple(shape), np.dtype(dtype)
                self.low = np.full(self.shape, low, dtype=self.dtype)
                self.high = np.full(self.shape, high, dtype=self.dtype)

            def contains(self, x):
                x = np.asarray(x)
                return x.shape == self.shape and x.dtype == self.dtype and bool(
                    np.all(x >= self.low)) and bool(np.all(x <= self.high))

        class Tuple:
            def __init__(self, spaces):
                self.spaces = tuple(spaces)

            def contains(self, x):
                return len(x) == len(self.spaces) and all(s.contains(v) for s, v in zip(self.spaces, x))

        class Dict:
            def __init__(self, spaces):
                self.spaces = dict(spaces)

            def contains(self, x):
                return set(x) == set(self.spaces) and all(s.contains(x[k]) for k, s in self.spaces.items())
    """,
}

CHECK = """
import json
import gymnasium
import numpy as np
import servobench
from servobench import env as env_module

env = gymnasium.make("servobench/FreeCamera-v0", episode={"timeout_s": 0.2})
obs, info = env.reset(seed=1)
obs, reward, terminated, truncated, info = env.step(np.zeros(6))
print(json.dumps({
    "subclass": issubclass(env_module.Env, gymnasium.Env),
    "dict_space": isinstance(env.observation_space, gymnasium.spaces.Dict),
    "box_action": isinstance(env.action_space, gymnasium.spaces.Box),
    "contains": env.observation_space.contains(obs),
    "ids": sorted(gymnasium.registry),
}))
env.close()
"""


def test_with_gymnasium_the_env_is_a_gymnasium_env_and_every_scenario_has_an_id(tmp_path):
    package = tmp_path / "gymnasium"
    package.mkdir()
    for name, text in STAND_IN.items():
        (package / name).write_text(textwrap.dedent(text))
    servobench_path = os.path.dirname(os.path.dirname(servobench.__file__))
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), servobench_path])}
    run = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True, env=environment, timeout=120)
    assert run.returncode == 0, run.stderr
    found = json.loads(run.stdout.strip().splitlines()[-1])
    assert found["subclass"] and found["dict_space"] and found["box_action"] and found["contains"]
    expected = {env_id(s["name"]) for s in servobench.scenarios()}
    assert "servobench/FreeCamera-v0" in expected and "servobench/PegInHole-v0" in expected
    assert set(found["ids"]) == expected


def env_id(scenario):
    return "servobench/" + "".join(p.capitalize() for p in scenario.split("_")) + "-v0"


def test_without_gymnasium_the_module_registers_nothing():
    from servobench import env as env_module

    assert env_module.gymnasium is None   # Debian 12: the duck-typed spaces
    assert env_module.gymnasium_id("peg_in_hole") == "servobench/PegInHole-v0"
