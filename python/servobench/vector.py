"""servobench.vector(n, scenario, **kwargs): n environments in n processes, each with its own
EGL context, stepped in parallel as Gymnasium's AsyncVectorEnv steps its
environments.

    envs = servobench.vector(2, "free_camera", sampled=...)
    obs, infos = envs.reset(seed=1)          # environment i reset with seed 1 + i
    obs, rewards, terminated, truncated, infos = envs.step(actions)   # actions: (n, 6)

Observations are batched: each array of an environment's observation stacked along a
first axis of n ("points": (n, cameras, points, 2); "images": per camera (n, H, W, 3)).
The images and depth maps travel in shared memory, written by each worker into its slot:
the batched arrays are views of it, valid until the next step() or reset() (copy what you
keep); only the small parts of an observation are pickled.
infos is one dict per environment. An environment whose episode ended is reset by the
next step() (its action then ignored: Gymnasium 1.x's next-step autoreset), with seed
None: its configuration's seed, so given seeds, the episodes are the same as one
environment's. The workers are spawned (not forked): each imports servobench anew. With no more
environments than cores, each worker is pinned to a core of its own (pin=False leaves them
to the scheduler): on 2 cores, lockstep steps of two rendering workers took 2.05 ms pinned
and 2.29 ms unpinned (one environment alone: 1.89 ms).
"""
import multiprocessing
import os

import numpy as np


def _worker(connection, scenario, kwargs, index, frames, cpu):
    import os
    from multiprocessing import shared_memory

    if cpu is not None:   # one core each: no migrations, and the lockstep waits less (measured)
        os.sched_setaffinity(0, {cpu})

    from . import env as env_module

    env = env_module.make(scenario, **kwargs)
    # each framed key's camera c: this worker's slot of the shared (n, ...) block
    blocks, slots = [], {}
    for key, cameras in frames.items():
        for c, (name, shape, dtype) in enumerate(cameras):
            block = shared_memory.SharedMemory(name=name)   # the parent made it and unlinks it
            blocks.append(block)
            slots[(key, c)] = np.ndarray(shape, dtype=dtype, buffer=block.buf)[index]

    def unframed(obs):
        # the images and depth maps into shared memory; the rest pickled
        small = {}
        for key, value in obs.items():
            if key in frames:
                for c, array in enumerate(value):
                    np.copyto(slots[(key, c)], array)
            else:
                small[key] = value
        return small

    try:
        while True:
            command, argument = connection.recv()
            if command == "reset":
                seed, options = argument
                obs, info = env.reset(seed=seed, options=options)
                connection.send(("ok", (unframed(obs), info)))
            elif command == "step":
                obs, reward, terminated, truncated, info = env.step(argument)
                connection.send(("ok", (unframed(obs), reward, terminated, truncated, info)))
            elif command == "record":
                connection.send(("ok", env.record()))
            elif command == "close":
                env.close()
                connection.send(("ok", None))
                return
    except Exception as e:  # noqa: BLE001 - what went wrong goes back to the caller, named
        connection.send(("error", f"{type(e).__name__}: {e}"))
    finally:
        slots.clear()
        for block in blocks:
            block.close()


def _stack(observations, framed):
    """The small parts stacked; the framed ones (images, depth) are the shared blocks."""
    out = {}
    for key, value in observations[0].items():
        out[key] = np.stack([o[key] for o in observations])
    out.update(framed)
    return out


class VectorEnv:
    def __init__(self, n, scenario, pin=True, **kwargs):
        self._closed, self._blocks, self._connections, self._processes = False, [], [], []
        if n < 1:
            raise ValueError(f"vector: n is {n}, at least 1")
        from multiprocessing import shared_memory

        from . import env as env_module

        context = multiprocessing.get_context("spawn")
        self.num_envs = n
        # the shapes of what is framed, from the spaces of one environment (made, not reset)
        space = env_module.make(scenario, **kwargs).observation_space
        self._framed, frames = {}, {}
        for key in ("images", "depth_m"):
            if key not in space.spaces:
                continue
            frames[key], views = [], []
            for camera in space.spaces[key].spaces:
                shape = (n,) + tuple(camera.shape)
                block = shared_memory.SharedMemory(create=True, size=int(np.prod(shape)) * camera.dtype.itemsize)
                self._blocks.append(block)
                frames[key].append((block.name, shape, camera.dtype.str))
                views.append(np.ndarray(shape, dtype=camera.dtype, buffer=block.buf))
            self._framed[key] = tuple(views)
        # with no more environments than cores, environment i runs on the i-th core
        cpus = sorted(os.sched_getaffinity(0))
        pinned = pin and n <= len(cpus)
        for i in range(n):
            parent, child = context.Pipe()
            process = context.Process(target=_worker, args=(child, scenario, kwargs, i, frames,
                                                            cpus[i] if pinned else None), daemon=True)
            process.start()
            self._connections.append(parent)
            self._processes.append(process)
        self._ended = [False] * n

    def _all(self, messages):
        for connection, message in zip(self._connections, messages):
            connection.send(message)
        results = []
        for i, connection in enumerate(self._connections):
            try:
                status, value = connection.recv()
            except (EOFError, OSError):
                raise RuntimeError(f"vector environment {i}: its process ended (exit code "
                                   f"{self._processes[i].exitcode})") from None
            if status == "error":
                raise RuntimeError(f"vector environment {i}: {value}")
            results.append(value)
        return results

    def reset(self, seed=None, options=None):
        """Resets every environment: seed an int (environment i gets seed + i), a list of
        n seeds, or None. Returns (batched obs, infos)."""
        seeds = [None] * self.num_envs if seed is None else (
            list(seed) if isinstance(seed, (list, tuple)) else [seed + i for i in range(self.num_envs)])
        if len(seeds) != self.num_envs:
            raise ValueError(f"reset: {len(seeds)} seeds for {self.num_envs} environments")
        results = self._all([("reset", (s, options)) for s in seeds])
        self._ended = [False] * self.num_envs
        return _stack([r[0] for r in results], self._framed), [r[1] for r in results]

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (self.num_envs, 6):
            raise ValueError(f"step: actions of shape ({self.num_envs}, 6), not {actions.shape}")
        messages = [("reset", (None, None)) if ended else ("step", a) for ended, a in zip(self._ended, actions)]
        results = self._all(messages)
        observations, rewards, terminated, truncated, infos = [], [], [], [], []
        for i, (ended, result) in enumerate(zip(self._ended, results)):
            if ended:   # reset by this step: its first observation, no reward
                obs, info = result
                observations.append(obs)
                rewards.append(0.0)
                terminated.append(False)
                truncated.append(False)
                infos.append(info)
                self._ended[i] = False
            else:
                obs, reward, term, trunc, info = result
                observations.append(obs)
                rewards.append(reward)
                terminated.append(term)
                truncated.append(trunc)
                infos.append(info)
                self._ended[i] = term or trunc
        return (_stack(observations, self._framed), np.asarray(rewards), np.asarray(terminated), np.asarray(truncated),
                infos)

    def records(self):
        """Each environment's record of its last ended episode."""
        return self._all([("record", None)] * self.num_envs)

    def close(self):
        if self._closed:
            return
        self._closed = True
        for connection in self._connections:
            try:
                connection.send(("close", None))
                connection.recv()
            except (OSError, EOFError):
                pass
        for process in self._processes:
            process.join(timeout=10)
            if process.is_alive():
                process.kill()
        self._framed = {}
        for block in self._blocks:
            block.close()
            block.unlink()
        self._blocks = []

    def __del__(self):
        self.close()


def vector(n, scenario, pin=True, **kwargs):
    """n environments of make(scenario, **kwargs), each in a process of its own (pin: with
    n at most the cores this process may use, environment i's process is kept on the i-th)."""
    return VectorEnv(n, scenario, pin=pin, **kwargs)
