"""Laws in numpy, for datasets and as examples of in-process laws: each takes protocol 2's
observation (a dict: points, desired_points, calibration, period_s, and true_points_E with
depth "dense") and returns the twist (v, ω) of E.

point_ibvs: Chaumette & Hutchinson 2006's point IBVS (eqs. 4–5, 11) at the current points
and their true depths, T = −λ L⁺ e / Δt with λ = 0.1: what the built-in point_ibvs with
depth "truth" computes (tests/python: equal within 1e-9 per twist).
"""
import numpy as np


def _twist_transform_C_from_E(camera):
    """The screw transform taking the twist of E to the camera's (X_CE's)."""
    R_EC = np.array(camera["X_EC"]["rotation"])
    p_EC = np.array(camera["X_EC"]["translation"])
    R_CE, p_CE = R_EC.T, -R_EC.T @ p_EC
    skew = np.array([[0, -p_CE[2], p_CE[1]], [p_CE[2], 0, -p_CE[0]], [-p_CE[1], p_CE[0], 0]])
    return np.block([[R_CE, skew @ R_CE], [np.zeros((3, 3)), R_CE]]), R_CE, p_CE


def point_ibvs(obs, info=None, gain=0.1):
    """The twist of E from the first camera's points (info: unused; the environment's)."""
    camera = obs["calibration"][0] if "calibration" in obs else info["calibration"][0]
    M, R_CE, p_CE = _twist_transform_C_from_E(camera)
    points = obs["points"][0]
    desired = (obs.get("desired_points") if "desired_points" in obs else info["desired_points"])[0]
    true_points = obs["true_points_E"] if "true_points_E" in obs else info["true_points_E"]
    rows, error = [], []
    for (u, v), (ud, vd), p_E in zip(points, desired, true_points):
        Z = (R_CE @ np.asarray(p_E) + p_CE)[2]
        x, y = (u - camera["u0"]) / camera["fu"], (v - camera["v0"]) / camera["fv"]
        rows.append(camera["fu"] * np.array([-1 / Z, 0, x / Z, x * y, -(1 + x * x), y]))
        rows.append(camera["fv"] * np.array([0, -1 / Z, y / Z, 1 + y * y, -x * y, -x]))
        error += [u - ud, v - vd]
    L = np.array(rows) @ M
    period = obs["period_s"] if "period_s" in obs else info["period_s"]
    return -gain * np.linalg.pinv(L) @ np.array(error) / period


point_ibvs.depth = "dense"


def projection_jacobian(obs, info=None, servo_factor=0.5, eta_px=0.5):
    """Pauli et al.'s law (eqs. 7–9) on the head scenarios' observation (Q, Q_star, Sv,
    J_model): C = s J⁺(Q* − Q), zero once the error a motion can remove, ‖J J⁺ (Q* − Q)‖,
    is within η; as the built-in projection_jacobian computes it (its C is clipped by the
    loop, as every TCP law's). Returns {"C", "done"}, the in-process TCP law's answer; an
    environment takes ["C"] as its action."""
    J = np.asarray(obs["J_model"], dtype=float)
    cols = J.shape[1]
    # the least-squares step by the normal equations, as the built-in law solves it (the
    # head's stacked J is ill-conditioned enough that the pseudo-inverse differs by 1e-5)
    full = np.linalg.solve(J.T @ J, J.T @ (np.asarray(obs["Q_star"]) - np.asarray(obs["Q"])))
    done = bool(np.linalg.norm(J @ full) <= eta_px)
    return {"C": np.zeros(cols) if done else servo_factor * full, "done": done}
