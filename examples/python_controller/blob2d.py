#!/usr/bin/python3
"""blob2d (Cervera et al., 2D: (u, v, theta) per blob and camera, eqs. 11-13 and 20) as an
external servobench controller, in Python with numpy (Debian's python3-numpy). It speaks
protocol servobench.controller/1 on stdin/stdout (docs/extending.md, "In any language: external controllers") and
computes what controllers/blob2d.cc computes, angles in degrees as blob2d's default:

  servobench run --controller external --command "/usr/bin/python3 examples/python_controller/blob2d.py" \\
      --gain 0.2 --perception ideal --out run.json

T = -Lambda L+ (s - s*) / dt, L+ the SVD pseudo-inverse with servobench's cut-off.
"""
import json
import math
import sys

import numpy as np

PROTOCOL = "servobench.controller/1"
DEG = 180 / math.pi   # theta feature units per radian


def skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def twist_transform(R, p):
    """V_A = M V_B for X_AB = (R, p) (Cervera et al., eq. 14)."""
    M = np.zeros((6, 6))
    M[:3, :3], M[:3, 3:], M[3:, 3:] = R, skew(p) @ R, R
    return M


def plane_normal(cam, u, v, theta):
    """The camera's interpretation plane of the image line through (u, v) at angle theta."""
    x, y = (u - cam["u0"]) / cam["fu"], (v - cam["v0"]) / cam["fv"]
    direction = np.array([-math.sin(theta) / cam["fu"], math.cos(theta) / cam["fv"], 0])
    n = np.cross([x, y, 1.0], direction)
    return n / np.linalg.norm(n)


def oriented_blob_interaction(f, cam, p_C, m_C):
    """The 3x6 interaction matrix of (u, v, theta) for the camera's own twist."""
    u, v, theta = f
    x, y, Z = (u - cam["u0"]) / cam["fu"], (v - cam["v0"]) / cam["fv"], p_C[2]
    L = np.zeros((3, 6))
    L[0] = cam["fu"] * np.array([-1 / Z, 0, x / Z, x * y, -(1 + x * x), y])
    L[1] = cam["fv"] * np.array([0, -1 / Z, y / Z, 1 + y * y, -x * y, -x])
    n_own = plane_normal(cam, u, v, theta)
    d = np.cross(n_own, m_C)
    P0 = m_C.dot(p_C) * np.cross(d, n_own) / d.dot(d)
    d_C = d / np.linalg.norm(d)
    n = np.cross(P0, d_C)
    n_dot = np.hstack([skew(d_C), skew(n)])
    a, b = n[0] / cam["fu"], n[1] / cam["fv"]
    L[2] = (a * n_dot[1] / cam["fv"] - b * n_dot[0] / cam["fu"]) / (a * a + b * b)
    return L


def wrap_line_angle(a):
    a = math.fmod(a, math.pi)
    if a <= -math.pi / 2:
        a += math.pi
    if a > math.pi / 2:
        a -= math.pi
    return a


def features(blobs):
    return np.array([x for c in (0, 1) for b in blobs
                     for x in (b["image"][c][0], b["image"][c][1], b["image"][c][2] * DEG)])


def interaction(blobs, calibration):
    n = len(blobs)
    L = np.zeros((6 * n, 6))
    for c in (0, 1):
        other, cam = 1 - c, calibration[c]
        R_EC, t_EC = np.array(cam["X_EC"]["rotation"]), np.array(cam["X_EC"]["translation"])
        R_CE, t_CE = R_EC.T, -R_EC.T @ t_EC
        R_CO = R_CE @ np.array(calibration[other]["X_EC"]["rotation"])
        M = twist_transform(R_CE, t_CE)
        for i, b in enumerate(blobs):
            p_C = R_CE @ np.array(b["p_E"]) + t_CE
            rows = oriented_blob_interaction(b["image"][c], cam, p_C, R_CO @ np.array(b["n_C"][other])) @ M
            rows[2] *= DEG
            L[3 * (c * n + i):3 * (c * n + i) + 3] = rows
    return L


def pseudo_inverse(L):
    U, S, Vt = np.linalg.svd(L, full_matrices=False)
    tolerance = S[0] * 1e-9 * max(L.shape) if S.size else 0.0
    inverse = np.array([1 / s if s > tolerance else 0.0 for s in S])
    return Vt.T @ np.diag(inverse) @ U.T


def main():
    hello = json.loads(sys.stdin.readline())
    if hello.get("protocol") != PROTOCOL:
        print(f"blob2d.py: expected protocol {PROTOCOL}, got {hello.get('protocol')}", file=sys.stderr)
        return 2
    params = hello["params"]
    gains = np.array(params["gains"], dtype=float)
    at = params.get("interaction", "current")
    print(json.dumps({"protocol": PROTOCOL}), flush=True)
    for line in sys.stdin:
        o = json.loads(line)
        s, s_star = features(o["blobs"]), features(o["desired"])
        e = s - s_star
        e[2::3] = [wrap_line_angle(x / DEG) * DEG for x in e[2::3]]
        if at == "current":
            L = interaction(o["blobs"], o["calibration"])
        elif at == "desired":
            L = interaction(o["desired"], o["calibration"])
        else:
            L = 0.5 * (interaction(o["blobs"], o["calibration"]) + interaction(o["desired"], o["calibration"]))
        twist = -(gains * (pseudo_inverse(L) @ e)) / o["period_s"]
        print(json.dumps({"twist_E": twist.tolist()}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
