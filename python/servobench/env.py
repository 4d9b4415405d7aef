"""A Gymnasium-style environment on any scenario: reset(seed) -> (obs, info), step(action)
-> (obs, reward, terminated, truncated, info), render(), close(), record(). The action is
the twist of E, or for the head scenarios (TCP-increment laws) the increment C of Sv.

The episode is servobench's own loop, run as `servobench run` runs it, with the law
"python" named servobench.env.Env.step: the harness's Episode stepped on the caller's
thread (_servobench.SteppedEpisode), each step() one Step with its action, the next
cycle's observation read as that law is given it. So the loop's limits, perturbations,
goal test and record are exactly run()'s: env.record() is the record servobench.run()
writes for the same configuration and the same actions.

obs:  "images"  per camera an H×W×3 uint8 RGB image, a read-only view of the loop's own
                frame (no copy; kept valid by the array itself)
      (the head scenarios: "Q", "Q_star", "Sv", "J_model", as their laws see them; their
      sizes are the task's, learned by one probe episode when the environment is made)
      "points"  the features the scenario measures: (cameras, points, 2) pixel centroids
      "depth_m" per camera the rendered depth (H×W float32, metres; privileged), with
                depth="dense"
info at reset: "desired_images", "desired_points", "calibration", "period_s"; with
depth="dense" at every step "true_points_E" (the points in E: privileged); at the end
"reason" and "reason_detail" (the record's).
reward: -(the mean distance of the points from the desired ones) / (the image diagonal),
or, with reward=NAME, 0 each step and the declared metric NAME at the end (negated where
lower is better).
terminated: the episode ended (converged, or a failure reason); truncated: at its timeout.

With gymnasium importable the class subclasses gymnasium.Env and its spaces are
gymnasium.spaces; without it (Debian 12 ships none) the same class runs with the
equivalent Box, Tuple and Dict below.
"""
import atexit
import json
import weakref

import numpy as np

from . import _servobench

try:
    import gymnasium
    from gymnasium import spaces as _spaces

    _EnvBase = gymnasium.Env
except ImportError:
    gymnasium = None
    _spaces = None
    _EnvBase = object


class Box:
    """gymnasium.spaces.Box's contract: shape, dtype, low/high bounds, contains, sample, seed."""

    def __init__(self, low, high, shape, dtype):
        self.shape, self.dtype = tuple(shape), np.dtype(dtype)
        self.low = np.full(self.shape, low, dtype=self.dtype)
        self.high = np.full(self.shape, high, dtype=self.dtype)
        self._rng = np.random.default_rng()

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and x.dtype == self.dtype and bool(np.all(x >= self.low))
                and bool(np.all(x <= self.high)))

    def sample(self):
        if np.issubdtype(self.dtype, np.integer):
            return self._rng.integers(self.low, self.high, endpoint=True, dtype=self.dtype)
        low = np.where(np.isfinite(self.low), self.low, -1.0)
        high = np.where(np.isfinite(self.high), self.high, 1.0)
        return self._rng.uniform(low, high).astype(self.dtype)

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class Tuple:
    def __init__(self, spaces):
        self.spaces = tuple(spaces)

    def seed(self, seed=None):
        return [s.seed(None if seed is None else seed + i) for i, s in enumerate(self.spaces)]

    def contains(self, x):
        return isinstance(x, tuple) and len(x) == len(self.spaces) and all(
            s.contains(v) for s, v in zip(self.spaces, x))

    def sample(self):
        return tuple(s.sample() for s in self.spaces)


class Dict:
    def __init__(self, spaces):
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def seed(self, seed=None):
        return [s.seed(None if seed is None else seed + i) for i, s in enumerate(self.spaces.values())]

    def contains(self, x):
        return isinstance(x, dict) and set(x) == set(self.spaces) and all(
            s.contains(x[k]) for k, s in self.spaces.items())

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}


def _box(low, high, shape, dtype):
    return _spaces.Box(low, high, shape, dtype) if _spaces else Box(low, high, shape, dtype)


def _tuple(items):
    return _spaces.Tuple(items) if _spaces else Tuple(items)


def _dict(items):
    return _spaces.Dict(items) if _spaces else Dict(items)


_LAW_NAME = "servobench.env.Env.step"   # the record's name of the law an environment steps
_in_flight = None           # weakly, the environment whose episode is in flight in this process
_environments = weakref.WeakSet()


def in_flight():
    """The environment whose episode is in flight in this process, or None (one that was
    dropped has ended its episode: Env.__del__)."""
    return _in_flight() if _in_flight is not None else None


def config_json(value, path="$"):
    """value (a configuration, spec or list of controllers) as JSON text; a number that is
    not finite (NaN, inf: JSON has none) or a value JSON cannot hold is a ValueError naming
    its path, as the command line names a spec's."""
    def check(v, where, depth=0):
        if depth > 100:   # the C++ reader's limit (kMaxJsonDepth)
            raise ValueError(f"{where}: nested deeper than 100")
        if isinstance(v, float) and not np.isfinite(v):
            raise ValueError(f"{where}: {v} is not a finite number")
        if isinstance(v, (np.generic, np.ndarray)):
            check(v.tolist(), where, depth)
        elif isinstance(v, dict):
            for k, x in v.items():
                if not isinstance(k, str):
                    raise ValueError(f"{where}: the key {k!r} is not a string")
                check(x, f"{where}.{k}", depth + 1)
        elif isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                check(x, f"{where}[{i}]", depth + 1)
        elif not (v is None or isinstance(v, (str, bool, int, float))):
            raise ValueError(f"{where}: {type(v).__name__} {v!r:.60} is not JSON (numbers, strings, lists, dicts)")

    check(value, path)
    return json.dumps(value, default=lambda v: v.tolist(), allow_nan=False)


@atexit.register
def _close_all():
    for env in list(_environments):
        env.close()


class Env(_EnvBase):
    """servobench.make(scenario, **scenario_params): see the module's docstring. images=False
    leaves the images out (ideal perception renders none)."""

    metadata = {"render_modes": ["rgb_array"]}
    render_mode = "rgb_array"

    def __init__(self, scenario, episode=None, seed=1, images=True, depth="none", reward="feature_error",
                 **scenario_params):
        if depth not in ("none", "dense"):
            raise ValueError(f"depth: '{depth}' (known: none, dense)")
        controller = {"name": "python", "callable": _LAW_NAME, "images": bool(images), "depth": depth}
        self._config = {"scenario": scenario, "scenario_params": scenario_params, "episode": dict(episode or {}),
                        "seed": seed, "controller": controller}
        command = json.loads(_servobench.resolve(config_json({**self._config, "controller": {}})))["command"]
        self._tcp = command == "tcp_increment"
        if self._tcp:   # a TCP-increment law sees Q, Q*, Sv and J: neither images nor depth
            self._config["controller"] = {"name": "python", "callable": _LAW_NAME}
        resolved = json.loads(_servobench.resolve(config_json(self._config)))
        self._config = resolved["config"]
        width, height = self._config["episode"]["width"], self._config["episode"]["height"]
        self._diagonal = float(np.hypot(width, height))
        self._episode = None
        self._obs = None
        self._record = None
        self._running = False
        if self._tcp:
            # Q's and Sv's sizes are the task's: one probe episode's first cycle tells them
            self.reset()
            m, n = len(self._message["Q"]), len(self._message["Sv"])
            self._finish()
            self._record = None
            observation = {"Q": _box(-np.inf, np.inf, (m,), np.float64), "Q_star": _box(-np.inf, np.inf, (m,), np.float64),
                           "Sv": _box(-np.inf, np.inf, (n,), np.float64),
                           "J_model": _box(-np.inf, np.inf, (m, n), np.float64)}
            self.action_space = _box(-np.inf, np.inf, (n,), np.float64)
        else:
            cameras, points = resolved["observables"]["cameras"], resolved["observables"]["points"]
            observation = {"points": _box(-np.inf, np.inf, (cameras, points, 2), np.float64)}
            if images:
                observation["images"] = _tuple([_box(0, 255, (height, width, 3), np.uint8) for _ in range(cameras)])
            if depth == "dense":
                observation["depth_m"] = _tuple([_box(0, np.inf, (height, width), np.float32) for _ in range(cameras)])
            self.action_space = _box(-np.inf, np.inf, (6,), np.float64)
        self.observation_space = _dict(observation)
        self._reward_metric = None
        if reward != "feature_error":
            metrics = {m["name"]: m for m in json.loads(_servobench.metrics())}
            if reward not in metrics:
                raise ValueError(f"reward: unknown metric '{reward}' (known: feature_error, {', '.join(sorted(metrics))})")
            self._reward_metric = metrics[reward]
        _environments.add(self)

    def _observation(self, message):
        if self._tcp:
            return {k: np.asarray(message[k], dtype=np.float64) for k in ("Q", "Q_star", "Sv", "J_model")}
        obs = {"points": np.asarray(message["points"], dtype=np.float64)}
        if "images" in message:
            obs["images"] = tuple(message["images"])
        if "depth_m" in message:
            obs["depth_m"] = tuple(message["depth_m"])
        return obs

    def _feature_reward(self):
        """The mean image distance of the points from the desired ones (for the head
        scenarios, the RMS of Q − Q*), px, over the image diagonal, negated."""
        return -self._feature_error_px / self._diagonal

    def _finish(self):
        """Ends the episode in flight, if any (its law fails: "the environment was reset or
        closed"), and keeps its record."""
        if not self._running:
            return
        self._episode.abort()
        self._ended()

    def _ended(self):
        """The episode has ended: its record, kept; or why it could not run."""
        global _in_flight
        self._running = False
        if in_flight() is self:
            _in_flight = None
        error = self._episode.error()
        if error:
            raise RuntimeError(error)
        self._record = json.loads(self._episode.record())
        return self._record

    def reset(self, seed=None, options=None):
        """A new episode (seed: the configuration's seed, which draws calibration noise and
        perturbations, and with a sampled start, the start as a sweep's seed does; options:
        {"scenario_params": {...}, "episode": {...}}, top-level fields for this episode).
        Returns (obs, info)."""
        global _in_flight
        self._finish()
        if in_flight() is not None:
            raise RuntimeError("another environment's episode is in flight in this process: close() it first")
        config = json.loads(json.dumps(self._config))
        if seed is not None:
            config["seed"] = int(seed)
            # a sampled start draws from its own stream and the seed, as a sweep's seeds do
            # (bench/sweep_spec.cc): so each seed is its own start
            start = config["scenario_params"].get("start")
            if isinstance(start, dict) and start.get("sampled"):
                start["seed"] = start["seed"] * 7919 + int(seed)
        for key in ("scenario_params", "episode"):
            config[key].update((options or {}).get(key, {}))
        self._episode = _servobench.SteppedEpisode(config_json(config))
        self._running = True
        _in_flight = weakref.ref(self)
        message = self._episode.begin()
        if message is None:
            record = self._ended()
            raise RuntimeError("the episode ended before its first cycle: " + record["metrics"]["reason"] + ": " +
                               record["metrics"].get("reason_detail", ""))
        self._obs, self._message = self._observation(message), message
        self._feature_error_px = self._episode.feature_error_px()
        if self._tcp:
            return self._obs, {"rotational": list(message["rotational"]), "cycle": message["cycle"]}
        info = {"desired_points": np.asarray(message["desired_points"], dtype=np.float64),
                "calibration": message["calibration"], "period_s": message["period_s"], "cycle": message["cycle"]}
        if "desired_images" in message:
            info["desired_images"] = tuple(message["desired_images"])
        if "true_points_E" in message:
            info["true_points_E"] = np.asarray(message["true_points_E"])   # privileged, with depth "dense"
        return self._obs, info

    def step(self, action):
        """Carries out the twist (v, ω) of E, m/s and rad/s, for one control period (the
        loop's limits apply); returns (obs, reward, terminated, truncated, info)."""
        if not self._running:
            raise RuntimeError("step() without an episode: reset() first (the last one ended)")
        # the action's shape and finiteness are checked by the episode (ValueError), which
        # reads it and never writes it
        message = self._episode.step(action)
        if message is not None:
            self._obs, self._message = self._observation(message), message
            self._feature_error_px = self._episode.feature_error_px()
            reward = 0.0 if self._reward_metric else self._feature_reward()
            info = {"cycle": message["cycle"]}
            if "true_points_E" in message:
                info["true_points_E"] = np.asarray(message["true_points_E"])   # privileged, with depth "dense"
            return self._obs, reward, False, False, info
        record = self._ended()
        metrics = record["metrics"]
        reason = metrics["reason"]
        if self._reward_metric:
            value = metrics.get(self._reward_metric["name"], 0.0)
            reward = -value if self._reward_metric["better"] == "lower" else value
        else:
            reward = self._feature_reward()
        info = {"reason": reason, "reason_detail": metrics.get("reason_detail", "")}
        return self._obs, float(reward), reason != "timeout", reason == "timeout", info

    def render(self):
        """The current frame: the first camera's image of the last observation (RGB; None
        without images)."""
        return None if self._obs is None or "images" not in self._obs else self._obs["images"][0]

    def record(self):
        """The record of the last episode that ended (as servobench.run returns it)."""
        return self._record

    def close(self):
        if getattr(self, "_running", False):
            self._finish()

    def __del__(self):
        # a dropped environment (a notebook cell run again: e = make(...) twice) ends its
        # episode, so that the process can run the next one
        try:
            self.close()
        except Exception:  # noqa: BLE001 - a finaliser raises nothing; the episode's record says how it ended
            pass


def make(scenario, **kwargs):
    """An environment on `scenario` (its scenario_params as keywords; episode={...} the
    loop's settings; seed, depth "none"|"dense", reward "feature_error"|a declared metric)."""
    return Env(scenario, **kwargs)


def gymnasium_id(scenario):
    """The Gymnasium id of a scenario: free_camera → servobench/FreeCamera-v0."""
    return "servobench/" + "".join(part.capitalize() for part in scenario.split("_")) + "-v0"


# every scenario's id, where gymnasium is there to register them
if gymnasium is not None:
    for _scenario in json.loads(_servobench.scenarios()):
        gymnasium.register(id=gymnasium_id(_scenario["name"]), entry_point=make,
                           kwargs={"scenario": _scenario["name"]})
