#!/usr/bin/python3
"""A learned law, end to end and small: collect the expert's samples on the poster
(servobench.collect), fit a linear model from the image difference to the expert's twist
(ridge regression on 32×24 grey differences, numpy only), then servo with it through the
environment from starts it has not seen. It shows the loop closes, not the state of the
art (a CNS-style network or DINO features would take the model's place).

    /usr/bin/python3 examples/python_learned/train_and_servo.py [WORK_DIR] [--episodes N]

Prints the model's fit and, per test start, the pose error before and after.
"""
import argparse
import pathlib
import sys
import tempfile

import numpy as np

import servobench

SIZE = (32, 24)   # the features: the grey difference image, this small
NEAR = {"t_m": [0, 0, 0.5], "thetau_deg": [0, 0, 0], "offset_spread_m": 0.02, "rotation_spread_deg": 6}


def features(image, desired):
    """The grey difference (current − desired), block-averaged to SIZE, in [−1, 1]."""
    def grey(rgb):
        g = rgb.astype(np.float64) @ np.array([0.299, 0.587, 0.114]) / 255
        h, w = g.shape
        bh, bw = h // SIZE[1], w // SIZE[0]
        return g[:bh * SIZE[1], :bw * SIZE[0]].reshape(SIZE[1], bh, SIZE[0], bw).mean(axis=(1, 3))
    return (grey(image) - grey(desired)).ravel()


def train(data, ridge=1e-4):
    X = np.stack([features(i, d) for i, d in zip(data["image"], data["desired"])])
    X = np.hstack([X, np.ones((len(X), 1))])
    Y = data["twist"]
    W = np.linalg.solve(X.T @ X + ridge * len(X) * np.eye(X.shape[1]), X.T @ Y)
    residual = Y - X @ W
    return W, 1 - (residual ** 2).sum() / ((Y - Y.mean(axis=0)) ** 2).sum()


def servo(W, seed, cycles=150):
    """The learned law from the sampled start of `seed`: the pose errors (mm, deg) at the
    start and at the end."""
    env = servobench.make("poster", start={"sampled": True, **NEAR}, episode={"timeout_s": cycles / 30})
    obs, info = env.reset(seed=seed)
    desired = info["desired_images"][0]
    done = False
    while not done:
        x = np.append(features(obs["images"][0], desired), 1)
        obs, reward, terminated, truncated, _ = env.step(x @ W)
        done = terminated or truncated
    errors = servobench.datasets.pose_errors(env.record())
    env.close()
    mm = np.linalg.norm(errors[:, :3], axis=1) * 1000
    deg = np.degrees(np.linalg.norm(errors[:, 3:], axis=1))
    return (mm[0], deg[0]), (mm[-1], deg[-1])


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("work", nargs="?", default=None)
    parser.add_argument("--episodes", type=int, default=12)
    parser.add_argument("--tests", type=int, default=3)
    args = parser.parse_args(argv)
    work = pathlib.Path(args.work or tempfile.mkdtemp(prefix="servobench-learned-"))
    servobench.collect(work / "data", scenario="poster", episodes=args.episodes, seed=1, start=NEAR,
                       episode={"timeout_s": 3})
    manifest, data = servobench.load_dataset(work / "data")
    W, r2 = train(data)
    print(f"trained on {manifest['samples']} samples of {len(manifest['seeds'])} episodes: R² {r2:.3f}")
    results = []
    for seed in range(1000, 1000 + args.tests):   # starts the model has not seen
        before, after = servo(W, seed)
        results.append((before, after))
        print(f"start {seed}: {before[0]:.1f} mm {before[1]:.2f}° -> {after[0]:.1f} mm {after[1]:.2f}°")
    return results


if __name__ == "__main__":
    main()
    sys.exit(0)
