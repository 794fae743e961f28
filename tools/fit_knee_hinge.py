"""Fit the fixed knee hinge that best reproduces gait2392's translating knee.

gait2392 moves the tibia origin along splines of knee angle (Yamaguchi & Zajac 1989). A hinge at
point c of the femur with the tibia origin at offset d from it (tibia frame) puts the tibia origin
at c + R(theta) d. This script fits c and d over 0..115 deg of flexion and prints them for
`src/jumpsim/model/body.toml` ([joints.knee]).

    python tools/fit_knee_hinge.py [path/to/gait2392_extract.json]
"""
import json
import sys

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import least_squares

path = sys.argv[1] if len(sys.argv) > 1 else "../shared/model-data/gait2392_extract.json"
tibia = next(b for b in json.load(open(path))["bodies"] if b["name"] == "tibia_r")
tx, ty = (t["function"] for t in tibia["joint"]["spatial_transform"][3:5])
theta = np.linspace(-2.0, 0.1, 200)  # knee_angle, flexion negative
target = np.stack([CubicSpline(tx["x"], tx["y"])(theta), CubicSpline(ty["x"], ty["y"])(theta)], 1)


def residual(p):
    c, d = p[:2], p[2:]
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    return (c + np.einsum("ijn,j->ni", rot, d) - target).ravel()


fit = least_squares(residual, [0.0, -0.4, 0.0, 0.0])
err = residual(fit.x)
print("hinge_in_femur =", np.round(fit.x[:2], 6).tolist(), "tibia_origin_from_hinge =", np.round(fit.x[2:], 6).tolist())
print(f"max error {np.abs(err).max() * 1000:.2f} mm, RMS {np.sqrt(np.mean(err ** 2)) * 1000:.2f} mm")
