#!/usr/bin/python3
"""Photometric visual servoing (Collewet & Marchand 2011, IEEE T-RO 27(4)) as an external
servobench law in Python on images: protocol servobench.controller/2, the images in shared
memory as numpy arrays (python/servobench_client.py). What controllers/photometric.cc
computes with its defaults, in numpy:

  servobench run --scenario poster --controller external --param controller.protocol=2 \\
      --param controller.images=true --param controller.depth=scalar \\
      --command "/usr/bin/python3 examples/python_controller/photometric.py" --out run.json

s = the grey level of every pixel but a 10 px border (I = 0.299 R + 0.587 G + 0.114 B),
L_I = -(grad_x I L_x + grad_y I L_y) at the desired image with Z the scalar depth prior
(ViSP's 7-tap derivative for the gradient), moved to E's twist; the law
T = -Lambda (H + mu diag H)^-1 L_I^T (I - I*) / dt with H = L_I^T L_I and mu = 0.01.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from servobench_client import Client  # noqa: E402

BORDER = 10
MU = 0.01


def grey(rgb):
    return rgb[..., 0] * 0.299 + rgb[..., 1] * 0.587 + rgb[..., 2] * 0.114


def derivative(image, axis):
    """ViSP's derivativeFilterX/Y: (2047 d1 + 913 d2 + 112 d3) / 8418, d_k = I[+k] - I[-k]."""
    I = np.moveaxis(image, axis, -1)
    out = np.zeros_like(I)
    n = I.shape[-1]
    for k, w in ((1, 2047), (2, 913), (3, 112)):
        out[..., 3:n - 3] += w * (I[..., 3 + k:n - 3 + k] - I[..., 3 - k:n - 3 - k])
    return np.moveaxis(out / 8418.0, -1, axis)


def twist_transform(R, p):
    """V_A = M V_B for X_AB = (R, p)."""
    skew = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    M = np.zeros((6, 6))
    M[:3, :3], M[:3, 3:], M[3:, 3:] = R, skew @ R, R
    return M


def interaction(image_rgb, camera, Z):
    """L_I of every pixel used, for E's twist."""
    I = grey(image_rgb.astype(np.float64))
    Iu, Iv = derivative(I, 1), derivative(I, 0)
    h, w = I.shape
    v, u = np.mgrid[BORDER:h - BORDER, BORDER:w - BORDER]
    x, y = (u - camera.u0) / camera.fu, (v - camera.v0) / camera.fv
    gx = (Iu[BORDER:h - BORDER, BORDER:w - BORDER] * camera.fu).ravel()
    gy = (Iv[BORDER:h - BORDER, BORDER:w - BORDER] * camera.fv).ravel()
    x, y = x.ravel(), y.ravel()
    Lx = np.stack([-1 / Z + 0 * x, 0 * x, x / Z, x * y, -(1 + x * x), y], axis=1)
    Ly = np.stack([0 * x, -1 / Z + 0 * x, y / Z, 1 + y * y, -x * y, -x], axis=1)
    L_C = -(gx[:, None] * Lx + gy[:, None] * Ly)
    R_CE = camera.R_EC.T
    return L_C @ twist_transform(R_CE, -R_CE @ camera.p_EC)


def features(image_rgb):
    return grey(image_rgb.astype(np.float64))[BORDER:-BORDER, BORDER:-BORDER].ravel()


def main():
    client = Client()
    gains = np.array(client.params["gains"], dtype=float)
    step = None   # (H + mu diag H)^-1 L*^T, once per episode
    for obs in client.observations():
        if obs.images is None or obs.depth_prior_m is None:
            print("photometric.py: declare images and depth scalar (controller.images, controller.depth)",
                  file=sys.stderr)
            return 2
        if step is None:
            L = interaction(obs.desired_images[0], obs.calibration[0], obs.depth_prior_m)
            H = L.T @ L
            step = np.linalg.solve(H + MU * np.diag(np.diag(H)), L.T)
            desired = features(obs.desired_images[0])
        error = features(obs.images[0]) - desired
        client.reply(-(gains * (step @ error)) / obs.period_s)
    return 0


if __name__ == "__main__":
    sys.exit(main())
