#!/usr/bin/python3
"""A protocol-2 law for tests/bench/external_images_test.cc: it checks, every cycle, that
each image is a read-only numpy view of the shared memory (its data address is the
mapping's plus the frame's offset, and the same bytes every cycle: no copy is made per
cycle), of the declared shape, and that the desired images came once; then it commands
nothing. A violation exits 3 with its reason on stderr (the episode: controller_error)."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from servobench_client import Client  # noqa: E402


def fail(why):
    print("zero_copy_law.py: " + why, file=sys.stderr)
    sys.exit(3)


def main():
    client = Client()
    addresses = None
    for obs in client.observations():
        base = np.frombuffer(client.frames.map, dtype=np.uint8).__array_interface__["data"][0]
        frames = obs.json["frames"]["images"]
        if len(obs.images) != obs.cameras or obs.desired_images is None:
            fail(f"{len(obs.images)} images for {obs.cameras} cameras, desired {obs.desired_images is not None}")
        if obs.cycle > 0 and "desired_frames" in obs.json:
            fail("the desired images were sent again")
        now = []
        for image, frame in zip(obs.images, frames):
            address = image.__array_interface__["data"][0]
            if address != base + frame["offset"]:
                fail("an image is not a view of the shared memory")
            if image.flags.writeable or image.shape != (frame["height"], frame["width"], 3):
                fail(f"an image is writeable or of shape {image.shape}")
            now.append(address)
        if addresses is not None and now != addresses:
            fail("the images moved between cycles")
        addresses = now
        client.reply([0, 0, 0, 0, 0, 0])
    return 0


if __name__ == "__main__":
    sys.exit(main())
