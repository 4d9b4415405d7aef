"""servobench.vector(n, scenario, **kwargs): n environments in n processes, each with its own
EGL context, stepped in parallel as Gymnasium's AsyncVectorEnv steps its
environments.

    envs = servobench.vector(2, "free_camera", sampled=...)
    obs, infos = envs.reset(seed=1)          # environment i reset with seed 1 + i
    obs, rewards, terminated, truncated, infos = envs.step(actions)   # actions: (n, 6)

Observations are batched: each array of an environment's observation stacked along a
first axis of n ("points": (n, cameras, points, 2); "images": per camera (n, H, W, 3)).
Every array of an observation travels in shared memory, written by each worker into its
slot. The images and depth maps are read-only views of it, valid until the next step() or
reset() (copy what you keep); the small arrays ("points", Q, ...) are copies of it.
infos is one dict per environment. An environment whose episode ended is reset by the
next step() (its action then ignored: Gymnasium 1.x's next-step autoreset), with seed
None: its configuration's seed, so given seeds, the episodes are the same as one
environment's. The workers are spawned (not forked): each imports servobench anew.

A step is a handshake through shared memory: the parent writes each action into its slot
and posts the worker's semaphore; the worker steps, writes its observation, reward and
flags, and pickles only its info back down a pipe. Pipes alone (the action and the reply
pickled each way, the images in shared memory as now) cost more a step: on 2 cores, stand-in workers busy for 0.95
ms a step locked step in 1.12 ms over pipes and 1.05 ms so (one run, one after the other).
With no more environments than cores, each worker is pinned to a core of its own
(pin=False leaves them to the scheduler), which shortened lockstep steps of two rendering
workers from 2.29 to 2.05 ms when it was made. servobench bench --python measures vector(2)
against one environment and against what the machine allows (docs/python.md).
"""
import multiprocessing
import os

import numpy as np

_STEP, _MESSAGE = 1, 2      # a worker's command: step with the action in its slot, or read the pipe
_FRAMED = ("images", "depth_m")   # observations handed out as views of the shared memory


def _leaves(space):
    """(key, camera, box) for each array of an observation: camera None for a key of one
    array, the index in the key's tuple for one of a camera each (images, depth_m)."""
    for key, sub in space.spaces.items():
        if hasattr(sub, "spaces"):
            for camera, box in enumerate(sub.spaces):
                yield key, camera, box
        else:
            yield key, None, sub


def _attach(layout, index):
    """This worker's slot of each shared (n, ...) block the parent made (and unlinks)."""
    from multiprocessing import shared_memory

    blocks, slots = [], {}
    for role, (name, shape, dtype) in layout.items():
        block = shared_memory.SharedMemory(name=name)
        blocks.append(block)
        slots[role] = np.ndarray(shape, dtype=dtype, buffer=block.buf)[index]
    return blocks, slots


def _worker(connection, go, scenario, kwargs, index, layout, cpu):
    if cpu is not None:   # one core each: no migrations, and the lockstep waits less (measured)
        os.sched_setaffinity(0, {cpu})

    from . import env as env_module

    blocks, slots = _attach(layout, index)
    command, action, result = slots.pop("command"), slots.pop("action"), slots.pop("result")

    def share(obs):
        # An image is an RGB view of the loop's BGR frame (channel stride -1): its BGR bytes
        # are copied as they lie, one contiguous copy (swapping the channels on the way took
        # 0.25-0.38 ms a step of a 320x240 image, a third of the step); the parent views them
        # as RGB.
        for (key, camera), slot in slots.items():
            value = obs[key] if camera is None else obs[key][camera]
            np.copyto(slot, value[..., ::-1] if key == "images" else value)

    try:
        env = env_module.make(scenario, **kwargs)
        while True:
            go.acquire()
            if command[0] == _STEP:
                obs, reward, terminated, truncated, reply = env.step(action)
                share(obs)
                result[:] = (reward, terminated, truncated)
            else:
                message, argument = connection.recv()
                if message == "reset":
                    seed, options = argument
                    obs, reply = env.reset(seed=seed, options=options)
                    share(obs)
                elif message == "record":
                    reply = env.record()
                else:   # close
                    env.close()
                    connection.send(("ok", None))
                    return
            connection.send(("ok", reply))
    except Exception as e:  # noqa: BLE001 - what went wrong goes back to the caller, named
        connection.send(("error", f"{type(e).__name__}: {e}"))
    finally:
        slots.clear()
        del command, action, result
        for block in blocks:
            block.close()


class VectorEnv:
    def __init__(self, n, scenario, pin=True, **kwargs):
        self._closed, self._blocks, self._connections, self._processes = False, [], [], []
        if n < 1:
            raise ValueError(f"vector: n is {n}, at least 1")
        from multiprocessing import shared_memory

        from . import env as env_module

        context = multiprocessing.get_context("spawn")
        self.num_envs = n
        # the shapes of the observation and the action, from one environment (made, not reset)
        single = env_module.make(scenario, **kwargs)
        self.single_observation_space, self.single_action_space = single.observation_space, single.action_space
        single.close()
        self._action_shape = (n,) + tuple(single.action_space.shape)
        roles = {"command": ((n, 1), np.int64), "action": (self._action_shape, np.float64),
                 "result": ((n, 3), np.float64)}   # result: reward, terminated, truncated
        for key, camera, box in _leaves(single.observation_space):
            roles[(key, camera)] = ((n,) + tuple(box.shape), np.dtype(box.dtype))
        layout, views = {}, {}
        for role, (shape, dtype) in roles.items():
            dtype = np.dtype(dtype)
            block = shared_memory.SharedMemory(create=True, size=max(1, int(np.prod(shape)) * dtype.itemsize))
            self._blocks.append(block)
            layout[role] = (block.name, shape, dtype.str)
            views[role] = np.ndarray(shape, dtype=dtype, buffer=block.buf)
        self._command, self._action, self._result = views.pop("command"), views.pop("action"), views.pop("result")
        for (key, camera), view in views.items():
            if key == "images":   # the block holds BGR, as the loop's frames do
                views[(key, camera)] = view = view[..., ::-1]
            view.flags.writeable = False   # read-only, as one environment's images are
        self._views = views
        # with no more environments than cores, environment i runs on the i-th core
        cpus = sorted(os.sched_getaffinity(0))
        pinned = pin and n <= len(cpus)
        self._go = []
        for i in range(n):
            parent, child = context.Pipe()
            go = context.Semaphore(0)
            process = context.Process(target=_worker, args=(child, go, scenario, kwargs, i, layout,
                                                            cpus[i] if pinned else None), daemon=True)
            process.start()
            child.close()   # the worker's end is the worker's alone: its exit ends the pipe
            self._connections.append(parent)
            self._processes.append(process)
            self._go.append(go)
        self._ended = [False] * n

    def _send(self, i, message=None):
        """Environment i steps with the action in its slot (message None), or reads message."""
        if message is None:
            self._command[i, 0] = _STEP
        else:
            self._command[i, 0] = _MESSAGE
            self._connections[i].send(message)
        self._go[i].release()

    def _reply(self, i):
        """Environment i's reply, once it has one, as (None, value) or (why it failed, None).
        A blocking read: a worker that dies ends its pipe (the parent holds no copy of the
        worker's end), and Connection.poll, a selector made anew each call, cost a step of
        two workers about 0.1 ms more (measured)."""
        try:
            status, value = self._connections[i].recv()
        except (EOFError, OSError):
            process = self._processes[i]
            process.join(timeout=10)
            return f"its process ended (exit code {process.exitcode})", None
        return (value, None) if status == "error" else (None, value)

    def _all(self, messages):
        """Sends each environment its message and waits for every reply (so that none is
        left unread when one fails); raises naming the first that failed."""
        for i, message in enumerate(messages):
            self._send(i, message)
        replies = [self._reply(i) for i in range(self.num_envs)]
        for i, (failure, _) in enumerate(replies):
            if failure:
                raise RuntimeError(f"vector environment {i}: {failure}")
        return [value for _, value in replies]

    def _observation(self):
        """The batched observation: views of the shared frames, copies of the rest."""
        obs = {}
        for (key, camera), view in self._views.items():
            value = view if key in _FRAMED else view.copy()
            if camera is None:
                obs[key] = value
            else:
                obs[key] = obs.get(key, ()) + (value,)
        return obs

    def reset(self, seed=None, options=None):
        """Resets every environment: seed an int (environment i gets seed + i), a list of
        n seeds, or None. Returns (batched obs, infos)."""
        seeds = [None] * self.num_envs if seed is None else (
            list(seed) if isinstance(seed, (list, tuple)) else [seed + i for i in range(self.num_envs)])
        if len(seeds) != self.num_envs:
            raise ValueError(f"reset: {len(seeds)} seeds for {self.num_envs} environments")
        infos = self._all([("reset", (s, options)) for s in seeds])
        self._ended = [False] * self.num_envs
        return self._observation(), infos

    def step(self, actions):
        """Steps every environment with its row of actions; one whose episode ended is reset
        instead (its row ignored). Returns (obs, rewards, terminated, truncated, infos)."""
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != self._action_shape:
            raise ValueError(f"step: actions of shape {self._action_shape}, not {actions.shape}")
        for i, row in enumerate(actions):
            if not self._ended[i] and not np.all(np.isfinite(row)):
                raise ValueError(f"step: environment {i}'s action is not finite: {row.tolist()}")
        np.copyto(self._action, actions)
        infos = self._all([("reset", (None, None)) if ended else None for ended in self._ended])
        rewards, terminated, truncated = self._result[:, 0].copy(), self._result[:, 1] != 0, self._result[:, 2] != 0
        for i, ended in enumerate(self._ended):
            if ended:   # reset by this step: its first observation, no reward
                rewards[i], terminated[i], truncated[i] = 0.0, False, False
        self._ended = list(terminated | truncated)
        return self._observation(), rewards, terminated, truncated, infos

    def records(self):
        """Each environment's record of its last ended episode."""
        return self._all([("record", None)] * self.num_envs)

    def close(self):
        if self._closed:
            return
        self._closed = True
        for i, process in enumerate(self._processes):
            try:
                if process.is_alive():
                    self._send(i, ("close", None))
                    self._connections[i].poll(10)
            except (OSError, EOFError):
                pass
        for process in self._processes:
            process.join(timeout=10)
            if process.is_alive():
                process.kill()
        self._views, self._command, self._action, self._result = {}, None, None, None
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
