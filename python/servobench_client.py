"""A client of servobench's external-controller protocol, version 2
("servobench.controller/2", docs/extending.md), for twist laws written in Python.

servobench starts the law's process once per episode and speaks JSON Lines on its stdin
and stdout; the images travel in shared memory that servobench makes, and that this
client maps once. Each observation's images are numpy arrays over that mapping: no copy
is made, and they are valid until the law's reply to that observation (the harness then
writes the next cycle's frames into the same bytes). Copy what must outlive a cycle.

    from servobench_client import Client

    client = Client()                      # reads the handshake, answers it
    for obs in client.observations():      # one per control cycle
        image = obs.images[0]              # H x W x 3 uint8, RGB, read-only view
        client.reply(twist_E)              # (vx, vy, vz, wx, wy, wz) of E, m/s and rad/s

Only the standard library and numpy (Debian's python3-numpy).
"""
import json
import mmap
import sys

import numpy as np

PROTOCOL = "servobench.controller/2"


class Camera:
    """One camera of the believed calibration: intrinsics and X_EC, the camera in E."""

    def __init__(self, j):
        self.fu, self.fv, self.u0, self.v0 = j["fu"], j["fv"], j["u0"], j["v0"]
        self.width, self.height = j["width"], j["height"]
        self.R_EC = np.array(j["X_EC"]["rotation"], dtype=float)
        self.p_EC = np.array(j["X_EC"]["translation"], dtype=float)


class Observation:
    """One control cycle, as numpy arrays. Fields absent from the line are None:
    images (what the law declared), depth_m (dense, privileged), depth_prior_m (scalar),
    true_points_E (dense, where the scenario knows them), blobs (the pliers only)."""

    def __init__(self, j, frames, desired_images, desired_depth):
        self.json = j
        self.cycle = j["cycle"]
        self.period_s = j["period_s"]
        self.cameras = j["cameras"]
        self.calibration = [Camera(c) for c in j["calibration"]]
        # per camera: an (n, 2) array of pixel (u, v)
        self.points = [np.asarray(p, dtype=float).reshape(-1, 2) for p in j["points"]]
        self.desired_points = [np.asarray(p, dtype=float).reshape(-1, 2) for p in j["desired_points"]]
        self.depth_prior_m = j.get("depth_prior_m")
        self.true_points_E = np.asarray(j["true_points_E"], dtype=float) if "true_points_E" in j else None
        self.blobs, self.desired_blobs = j.get("blobs"), j.get("desired_blobs")
        self.images = frames.images(j["frames"]) if "frames" in j else None
        self.depth_m = frames.depth(j["frames"]) if "frames" in j and "depth_m" in j["frames"] else None
        self.desired_images = desired_images
        self.desired_depth_m = desired_depth


class SharedFrames:
    """The shared memory servobench names in an observation's "shm", mapped read-only."""

    def __init__(self):
        self.map = None

    def attach(self, shm):
        if self.map is not None:
            self.map.close()
        with open(shm["path"], "rb") as f:
            self.map = mmap.mmap(f.fileno(), shm["bytes"], access=mmap.ACCESS_READ)

    def images(self, frames):
        # views over the mapping (np.ndarray with buffer=: no copy), read-only
        return [np.ndarray((f["height"], f["width"], 3), dtype=np.uint8, buffer=self.map, offset=f["offset"])
                for f in frames["images"]]

    def depth(self, frames):
        return [np.ndarray((f["height"], f["width"]), dtype=np.float32, buffer=self.map, offset=f["offset"])
                for f in frames["depth_m"]]


class Client:
    """The law's side of protocol 2 on stdin/stdout (or the given binary streams)."""

    def __init__(self, stdin=None, stdout=None):
        self.stdin = stdin if stdin is not None else sys.stdin.buffer
        self.stdout = stdout if stdout is not None else sys.stdout.buffer
        self.hello = json.loads(self.stdin.readline())
        if self.hello.get("protocol") != PROTOCOL or self.hello.get("law") != "twist":
            raise SystemExit(f"servobench_client: expected {PROTOCOL} for a twist law, got {self.hello}")
        self.params = self.hello["params"]
        self.period_s = self.hello["period_s"]
        self.declared = self.hello.get("observation", {})
        self.frames = SharedFrames()
        self.desired_images = self.desired_depth = None
        self._send({"protocol": PROTOCOL})

    def _send(self, j):
        self.stdout.write((json.dumps(j) + "\n").encode())
        self.stdout.flush()

    def observations(self):
        """One Observation per control cycle, until servobench closes the pipe."""
        for line in self.stdin:
            j = json.loads(line)
            if "shm" in j:
                self.frames.attach(j["shm"])
            if "desired_frames" in j:
                self.desired_images = self.frames.images(j["desired_frames"])
                if "depth_m" in j["desired_frames"]:
                    self.desired_depth = self.frames.depth(j["desired_frames"])
            yield Observation(j, self.frames, self.desired_images, self.desired_depth)

    def reply(self, twist_E):
        """The twist of E for this cycle: (vx, vy, vz, wx, wy, wz), m/s and rad/s."""
        self._send({"twist_E": [float(x) for x in twist_E]})
