#!/usr/bin/python3
"""Pauli et al.'s TCP-increment law (eqs. 6-9: C = s J+ (Q* - Q), no step once the error a
motion can remove, |J J+ (Q* - Q)|, is within eta) as an external servobench controller
for the head scenarios, in Python with numpy. It computes what projection_jacobian does
(controllers/tcp_servo.cc); servobench clips C to max_step_m / max_step_rad as for every
TCP law:

  servobench run --scenario optical_axis --controller external \\
      --command "/usr/bin/python3 examples/python_controller/projection_jacobian.py" --out run.json
"""
import json
import sys

import numpy as np

PROTOCOL = "servobench.controller/1"


def main():
    hello = json.loads(sys.stdin.readline())
    if hello.get("protocol") != PROTOCOL or hello.get("law") != "tcp_increment":
        print(f"projection_jacobian.py: expected {PROTOCOL} for a tcp_increment law, got {hello}", file=sys.stderr)
        return 2
    params = hello["params"]
    s, eta = params["servo_factor"], params["eta_px"]
    print(json.dumps({"protocol": PROTOCOL}), flush=True)
    for line in sys.stdin:
        o = json.loads(line)
        J = np.array(o["J_model"])
        error = np.array(o["Q_star"]) - np.array(o["Q"])
        full = np.linalg.solve(J.T @ J, J.T @ error)   # J+ e for a J of full column rank
        done = bool(np.linalg.norm(J @ full) <= eta)
        C = np.zeros_like(full) if done else s * full
        print(json.dumps({"C": C.tolist(), "done": done}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
