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

A step is a handshake through shared memory: the parent writes each action into its slot,
bumps the slot's sequence number and posts the worker's semaphore; the worker steps,
writes its observation, reward and flags and its info (pickled) into its slot, bumps its
reply's number and posts the parent's semaphore. Nothing goes down a pipe in a step (the
pipe carries reset, record and close, and a worker's last words). A side that waits spins
first, yielding its core, for up to spin_s (default 2 ms) before it blocks on the
semaphore: on a virtual machine a blocked process's core goes idle, and waking it waits for
the host (on this 2-core VM, quiet host, vector(2) against one environment: a median 1.85x
spinning, 1.77x blocking at once; docs/python.md). Images are copied as
the loop's BGR bytes (swapping channels on the way cost a third of a step). With no more
environments than cores, each worker is pinned to a core of its own (pin=False leaves them
to the scheduler), which shortened lockstep steps of two rendering workers from 2.29 to
2.05 ms when it was made. servobench bench --python measures vector(2) against one
environment and against what the machine allows (docs/python.md).
"""
import multiprocessing
import os
import pickle
import threading
import time

import numpy as np

_STEP, _MESSAGE = 1, 2      # a worker's command: step with the action in its slot, or read the pipe
_FRAMED = ("images", "depth_m")   # observations handed out as views of the shared memory
_INFO_BYTES = 1 << 16       # room for a step's pickled info in shared memory; a larger one goes down the pipe
_ON_PIPE = -1               # the info's length when it went down the pipe
_LIVENESS_S = 0.05          # a blocked parent looks whether the worker still lives this often


def _spin_until(ready, seconds):
    """Spins, yielding the core to anything else runnable, until ready() or `seconds` have
    passed; the caller blocks on its semaphore afterwards either way (the semaphore, not the
    spinning, orders the shared memory's writes and reads)."""
    if seconds <= 0 or ready():
        return
    clock, yield_core = time.perf_counter, os.sched_yield
    deadline = clock() + seconds
    while not ready() and clock() < deadline:
        yield_core()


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


def _die_with(parent, with_signal):
    """This worker ends when its parent does: with_signal, by the kernel's SIGKILL
    (PR_SET_PDEATHSIG; only where the parent's creating thread is its main one, for the signal
    comes when that thread ends); always, by the waits' liveness check (_wait)."""
    if with_signal:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, 9, 0, 0, 0)   # PR_SET_PDEATHSIG, SIGKILL
    if os.getppid() != parent:   # it died before the signal was asked for
        os._exit(1)


def _wait(go, parent):
    """Blocks on the worker's semaphore, looking every _LIVENESS_S whether the parent lives
    (a worker whose parent was killed would wait for ever, holding its shared memory)."""
    while not go.acquire(timeout=_LIVENESS_S):
        if os.getppid() != parent:
            os._exit(1)


def _worker(connection, go, done, scenario, kwargs, index, layout, cpu, spin_s, parent, parent_signal):
    _die_with(parent, parent_signal)
    if cpu is not None:   # one core each: no migrations, and the lockstep waits less (measured)
        os.sched_setaffinity(0, {cpu})

    from . import env as env_module

    blocks, slots = _attach(layout, index)
    connection.send(("attached", None))   # the parent can unlink the blocks' names now
    command, action, result = slots.pop("command"), slots.pop("action"), slots.pop("result")
    reply, info_bytes = slots.pop("reply"), slots.pop("info")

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
        sequence = 0
        while True:
            _spin_until(lambda: command[1] != sequence, spin_s)
            _wait(go, parent)
            sequence = int(command[1])
            if command[0] == _STEP:
                obs, reward, terminated, truncated, info = env.step(action)
                share(obs)
                result[:] = (reward, terminated, truncated)
                data = pickle.dumps(info, protocol=pickle.HIGHEST_PROTOCOL)
                if len(data) <= info_bytes.size:
                    info_bytes[:len(data)] = np.frombuffer(data, dtype=np.uint8)
                    reply[1] = len(data)
                else:
                    connection.send(("ok", info))
                    reply[1] = _ON_PIPE
                reply[0] = sequence
                done.release()
                continue
            message, argument = connection.recv()
            if message == "reset":
                seed, options = argument
                obs, answer = env.reset(seed=seed, options=options)
                share(obs)
            elif message == "record":
                answer = env.record()
            else:   # close
                env.close()
                connection.send(("ok", None))
                return
            connection.send(("ok", answer))
    except Exception as e:  # noqa: BLE001 - what went wrong goes back to the caller, named
        connection.send(("error", f"{type(e).__name__}: {e}"))
    finally:
        slots.clear()
        del command, action, result, reply, info_bytes
        for block in blocks:
            block.close()


class VectorEnv:
    def __init__(self, n, scenario, pin=True, spin_s=0.002, **kwargs):
        self._closed, self._blocks, self._connections, self._processes = False, [], [], []
        if n < 1:
            raise ValueError(f"vector: n is {n}, at least 1")
        if isinstance(spin_s, bool) or not isinstance(spin_s, (int, float)) or not 0 <= spin_s <= 1:
            raise ValueError(f"vector: spin_s is {spin_s!r}, a number of seconds from 0 to 1")
        self._spin_s = spin_s
        from multiprocessing import shared_memory

        from . import env as env_module

        context = multiprocessing.get_context("spawn")
        self.num_envs = n
        # the shapes of the observation and the action, from one environment (made, not reset)
        single = env_module.make(scenario, **kwargs)
        self.single_observation_space, self.single_action_space = single.observation_space, single.action_space
        single.close()
        self._action_shape = (n,) + tuple(single.action_space.shape)
        # command: what to do, its sequence number; result: reward, terminated, truncated;
        # reply: the sequence number of the command done, the length of its pickled info
        roles = {"command": ((n, 2), np.int64), "action": (self._action_shape, np.float64),
                 "result": ((n, 3), np.float64), "reply": ((n, 2), np.int64),
                 "info": ((n, _INFO_BYTES), np.uint8)}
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
        self._reply_slots, self._info = views.pop("reply"), views.pop("info")
        for (key, camera), view in views.items():
            if key == "images":   # the block holds BGR, as the loop's frames do
                views[(key, camera)] = view = view[..., ::-1]
            view.flags.writeable = False   # read-only, as one environment's images are
        self._views = views
        # (key, camera, view, handed out as a view) for each array of the batched observation
        self._leaves = [(key, camera, view, key in _FRAMED) for (key, camera), view in views.items()]
        # with no more environments than cores, environment i runs on the i-th core
        cpus = sorted(os.sched_getaffinity(0))
        pinned = pin and n <= len(cpus)
        # the workers die with this process (_die_with): the kernel's signal where this is the
        # main thread (it comes when the creating thread ends), their liveness checks always
        main = threading.current_thread() is threading.main_thread()
        self._go, self._done, self._sequence = [], [], [0] * n
        for i in range(n):
            parent, child = context.Pipe()
            go, done = context.Semaphore(0), context.Semaphore(0)
            process = context.Process(target=_worker, args=(child, go, done, scenario, kwargs, i, layout,
                                                            cpus[i] if pinned else None, spin_s, os.getpid(), main),
                                      daemon=True)
            process.start()
            child.close()   # the worker's end is the worker's alone: its exit ends the pipe
            self._connections.append(parent)
            self._processes.append(process)
            self._go.append(go)
            self._done.append(done)
        self._ended = [False] * n
        # once every worker has mapped its blocks, their names go: nothing is left in /dev/shm
        # however this process or its workers end (the mappings stay)
        try:
            for i in range(n):
                failure, _ = self._pipe_reply(i)
                if failure:
                    raise RuntimeError(f"vector environment {i}: {failure}")
        except BaseException:
            for block in self._blocks:
                block.unlink()
            self.close()
            raise
        for block in self._blocks:
            block.unlink()

    def _send(self, i, message=None):
        """Environment i steps with the action in its slot (message None), or reads message."""
        if message is None:
            self._command[i, 0] = _STEP
        else:
            self._command[i, 0] = _MESSAGE
            self._connections[i].send(message)
        self._sequence[i] += 1
        self._command[i, 1] = self._sequence[i]
        self._go[i].release()

    def _reply(self, i, message=None):
        """Environment i's reply to its step (message None) or message, once it has one, as
        (None, value) or (why it failed, None)."""
        if message is None:
            return self._step_reply(i)
        return self._pipe_reply(i)

    def _pipe_reply(self, i):
        """A blocking read: a worker that dies ends its pipe (the parent holds no copy of the
        worker's end)."""
        try:
            status, value = self._connections[i].recv()
        except (EOFError, OSError):
            process = self._processes[i]
            process.join(timeout=10)
            return f"its process ended (exit code {process.exitcode})", None
        return (value, None) if status == "error" else (None, value)

    def _step_reply(self, i):
        """The step's info from the worker's slot, once its reply's number is the command's;
        a worker that ended meanwhile is named by its last words on the pipe, or its exit."""
        reply, sequence = self._reply_slots[i], self._sequence[i]
        _spin_until(lambda: reply[0] == sequence, self._spin_s)
        while not self._done[i].acquire(timeout=_LIVENESS_S):
            if not self._processes[i].is_alive():
                return self._pipe_reply(i)
        length = int(reply[1])
        if length == _ON_PIPE:
            return self._pipe_reply(i)
        return None, pickle.loads(self._info[i, :length].data)

    def _all(self, messages):
        """Sends each environment its message and waits for every reply (so that none is
        left unread when one fails); raises naming the first that failed."""
        for i, message in enumerate(messages):
            self._send(i, message)
        replies = [self._reply(i, message) for i, message in enumerate(messages)]
        for i, (failure, _) in enumerate(replies):
            if failure:
                raise RuntimeError(f"vector environment {i}: {failure}")
        return [value for _, value in replies]

    def _observation(self):
        """The batched observation: views of the shared frames, copies of the rest."""
        obs = {}
        for key, camera, view, framed in self._leaves:
            value = view if framed else view.copy()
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
        finite = np.isfinite(actions).all(axis=1)
        if not finite.all():
            for i in np.flatnonzero(~finite):
                if not self._ended[i]:
                    raise ValueError(f"step: environment {i}'s action is not finite: {actions[i].tolist()}")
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
        self._views, self._leaves, self._command, self._action, self._result = {}, [], None, None, None
        self._reply_slots, self._info = None, None
        for block in self._blocks:
            block.close()   # unlinked once the workers had mapped it
        self._blocks = []

    def __del__(self):
        self.close()


def vector(n, scenario, pin=True, spin_s=0.002, **kwargs):
    """n environments of make(scenario, **kwargs), each in a process of its own (pin: with
    n at most the cores this process may use, environment i's process is kept on the i-th;
    spin_s: how long a side waiting for the other spins, yielding its core, before it
    blocks, 0 to 1 s)."""
    return VectorEnv(n, scenario, pin=pin, spin_s=spin_s, **kwargs)
