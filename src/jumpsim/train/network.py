"""The paper's three-layer feed-forward network: (squat %, height %) -> the 39 pattern parameters,
fitted by Levenberg-Marquardt (Hagan & Menhaj 1994) to a grid of optimal patterns.

    net = fit_network(X, Y, hidden=8)       # X: (n, 2) inputs, Y: (n, 39) pattern vectors
    net.pattern(95.0, 80.0)                 # a Pattern, inside the bounds
    net.save("network.json"); Network.load("network.json")   # with its metadata, version-checked

A countermovement jump's network is the same with (depth %, height %) -> its 52 parameters
(pattern.CountermovementPattern): its motion follows from the width of the patterns it is fitted to
and is in its weights file.

Inputs are scaled from their ranges (the squat's 80..130 %, the height's 50..100 %) to [-1, 1] and
outputs from the pattern bounds to [0, 1]; the hidden layer is tanh, the output layer linear, and a
prediction is clipped to the bounds. The fit minimises the squared errors plus a small weight decay
`decay * |weights|^2` (a prior that keeps a small data set from being over-fitted, MacKay 1992), by
scipy's MINPACK Levenberg-Marquardt with an analytic Jacobian, from several random starts (Nguyen &
Widrow 1990 scaling). The output layer, linear in its weights, is solved exactly at every step
(variable projection, _Projection): the same minimum as Levenberg-Marquardt on all weights at once,
with a Jacobian of 3 x hidden columns instead of 42 x hidden + 39.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares
from threadpoolctl import threadpool_limits

from jumpsim.files import atomic_write_json
from jumpsim.model import PATTERN_GROUPS, model_fingerprint
from jumpsim.ranges import DEFAULT_MOTION, HEIGHT_RANGE, START_RANGES
from jumpsim.pattern import PATTERN_TYPES

FORMAT = "jumpsim-network/1"
INPUTS_OF = {"sj": ("squat_percent", "height_percent"), "cmj": ("depth_percent", "height_percent")}
INPUT_RANGES = {m: (r, HEIGHT_RANGE) for m, r in START_RANGES.items()}
OUTPUTS_OF = {m: tuple(f"{g}.{f}" for f in kind.FIELDS for g in PATTERN_GROUPS)  # the vector() order
              for m, kind in PATTERN_TYPES.items()}
INPUTS, OUTPUTS = INPUTS_OF[DEFAULT_MOTION], OUTPUTS_OF[DEFAULT_MOTION]
DEFAULT_DECAY = 1e-4


class NetworkError(ValueError):
    """A weights file that is not one, or was trained for another model."""


def _scale_inputs(X, motion: str = DEFAULT_MOTION) -> np.ndarray:
    lo, hi = np.array(INPUT_RANGES[motion], float).T
    return 2.0 * (np.atleast_2d(np.asarray(X, float)) - lo) / (hi - lo) - 1.0


def motion_of(Y) -> str:
    """The motion whose pattern vectors are as wide as Y's rows."""
    width = np.shape(np.atleast_2d(Y))[1]
    for motion, kind in PATTERN_TYPES.items():
        if kind.size() == width:
            return motion
    raise ValueError(f"pattern vectors of {width} numbers: no motion's (" +
                     ", ".join(f"{m}: {k.size()}" for m, k in PATTERN_TYPES.items()) + ")")


def scale_outputs(Y) -> np.ndarray:
    """Pattern vectors (n, 39 or 52) as fractions of each parameter's range: what the network learns."""
    lo, hi = PATTERN_TYPES[motion_of(Y)].bounds()
    return (np.atleast_2d(np.asarray(Y, float)) - lo) / (hi - lo)


@dataclass
class Network:
    w1: np.ndarray   # (hidden, 2)
    b1: np.ndarray   # (hidden,)
    w2: np.ndarray   # (39, hidden); a countermovement jump's (52, hidden)
    b2: np.ndarray   # (39,) or (52,)
    meta: dict = field(default_factory=dict)
    motion: str = DEFAULT_MOTION

    @property
    def pattern_type(self):
        return PATTERN_TYPES[self.motion]

    @property
    def hidden(self) -> int:
        return len(self.b1)

    def outputs(self, X) -> np.ndarray:
        """Normalised outputs (n, 39 or 52), unclipped, for inputs (n, 2) in percent."""
        h = np.tanh(_scale_inputs(X, self.motion) @ self.w1.T + self.b1)
        return h @ self.w2.T + self.b2

    def vectors(self, X) -> np.ndarray:
        """Pattern vectors (n, 39 or 52) inside the bounds."""
        lo, hi = self.pattern_type.bounds()
        return lo + np.clip(self.outputs(X), 0.0, 1.0) * (hi - lo)

    def pattern(self, start_percent: float, height_percent: float):
        """The pattern at a start (the squat, or a countermovement jump's depth) and height (%)."""
        return self.pattern_type.from_vector(self.vectors([[start_percent, height_percent]])[0])

    # ---- the parameter vector of the fit ----
    def theta(self) -> np.ndarray:
        return np.concatenate([self.w1.ravel(), self.b1, self.w2.ravel(), self.b2])

    @classmethod
    def from_theta(cls, theta: np.ndarray, hidden: int, meta: dict | None = None,
                   motion: str = DEFAULT_MOTION) -> "Network":
        n_out = len(OUTPUTS_OF[motion])
        i = np.cumsum([0, 2 * hidden, hidden, n_out * hidden, n_out])
        return cls(theta[i[0]:i[1]].reshape(hidden, 2), theta[i[1]:i[2]], theta[i[2]:i[3]].reshape(n_out, hidden),
                   theta[i[3]:i[4]], dict(meta or {}), motion)

    # ---- the weights file ----
    def to_dict(self) -> dict:
        motion = {} if self.motion == DEFAULT_MOTION else {"motion": self.motion}
        return {"format": FORMAT, **self.meta, **motion, "model": model_fingerprint(),
                "inputs": list(INPUTS_OF[self.motion]), "outputs": list(OUTPUTS_OF[self.motion]),
                "input_ranges": [list(r) for r in INPUT_RANGES[self.motion]],
                "output_bounds": [b.tolist() for b in self.pattern_type.bounds()], "hidden": self.hidden,
                "activation": "tanh", "w1": self.w1.tolist(), "b1": self.b1.tolist(), "w2": self.w2.tolist(),
                "b2": self.b2.tolist()}

    def save(self, path: str | Path) -> Path:
        return atomic_write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> "Network":
        try:
            doc = json.loads(Path(path).read_text())
        except (OSError, ValueError) as err:
            raise NetworkError(f"network {str(path)!r}: cannot read it ({err})") from err
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise NetworkError(f"network {str(path)!r}: not a jumpsim network ({FORMAT}) file")
        if doc.get("model") != model_fingerprint():
            raise NetworkError(f"network {str(path)!r} was trained for another model (fingerprint "
                               f"{doc.get('model')}, this one {model_fingerprint()}): retrain it "
                               "(jumpsim train-grid, then jumpsim train-network)")
        motion = doc.get("motion", DEFAULT_MOTION)
        if motion not in OUTPUTS_OF or doc.get("outputs") != list(OUTPUTS_OF[motion]) or \
                doc.get("inputs") != list(INPUTS_OF[motion]):
            raise NetworkError(f"network {str(path)!r}: its motion, inputs or outputs are not this version's")
        arrays = {k: np.asarray(doc[k], float) for k in ("w1", "b1", "w2", "b2")}
        meta = {k: v for k, v in doc.items() if k not in arrays and k not in (
            "format", "model", "motion", "inputs", "outputs", "input_ranges", "output_bounds", "hidden",
            "activation")}
        return cls(**arrays, meta=meta, motion=motion)


class _Projection:
    """Variable projection (Golub & Pereyra 1973): for hidden weights theta = (W1, b1) the output
    layer (W2, b2) that fits best is a linear least-squares (ridge) solution, so the fit only has to
    search theta. With A = [h, 1] stacked over [sqrt(decay) I] and the targets over zeros, the
    residual is r(theta) = A C - T with C = A^+ T, and its exact derivative is
    dr/dtheta_k = P (dA_k C) - (A^+)^T dA_k^T r, P = I - A A^+ (the projection off A's columns)."""

    def __init__(self, hidden: int, U: np.ndarray, T: np.ndarray, decay: float, motion: str):
        self.hidden, self.U, self.decay, self.motion = hidden, U, decay, motion
        self.n, self.p = len(U), hidden + 1
        self.T = np.vstack([T, np.zeros((self.p, T.shape[1]))])
        self.root = np.sqrt(decay)

    def solve(self, theta):
        """Hidden activations h, and the QR of A, the output layer C (p x out) and the residual."""
        w1, b1 = theta[:2 * self.hidden].reshape(self.hidden, 2), theta[2 * self.hidden:]
        h = np.tanh(self.U @ w1.T + b1)
        A = np.vstack([np.hstack([h, np.ones((self.n, 1))]), self.root * np.eye(self.p)])
        q, r = np.linalg.qr(A)
        C = np.linalg.solve(r, q.T @ self.T)
        return h, w1, q, r, C, A @ C - self.T

    def fun(self, theta):
        return np.concatenate([self.solve(theta)[5].ravel(), self.root * theta])

    def jac(self, theta):
        h, w1, q, r, C, res = self.solve(theta)
        dh = 1.0 - h ** 2
        columns = []
        for k in range(3 * self.hidden):       # w1[j, 0], w1[j, 1] for each j, then b1[j]
            j, i = (k // 2, k % 2) if k < 2 * self.hidden else (k - 2 * self.hidden, None)
            a = dh[:, j] * (self.U[:, i] if i is not None else 1.0)   # d A[:, j] / d theta_k
            dA_C = np.zeros_like(self.T)
            dA_C[:self.n] = np.outer(a, C[j])
            first = dA_C - q @ (q.T @ dA_C)
            M = np.zeros((self.p, self.T.shape[1]))
            M[j] = a @ res[:self.n]
            second = q @ np.linalg.solve(r.T, M)
            columns.append((first - second).ravel())
        J = np.stack(columns, axis=1)
        return np.vstack([J, self.root * np.eye(len(theta))])

    def network(self, theta) -> Network:
        _, w1, _, _, C, _ = self.solve(theta)
        return Network(w1, theta[2 * self.hidden:].copy(), C[:-1].T.copy(), C[-1].copy(), motion=self.motion)


def _initial_theta(hidden: int, rng: np.random.Generator) -> np.ndarray:
    """Nguyen-Widrow: hidden units spread over the input square."""
    w1 = rng.uniform(-1.0, 1.0, (hidden, 2))
    w1 *= 0.7 * hidden ** 0.5 / np.linalg.norm(w1, axis=1, keepdims=True)
    b1 = rng.uniform(-1.0, 1.0, hidden) * np.linalg.norm(w1, axis=1)
    return np.concatenate([w1.ravel(), b1])


def fit_network(X, Y, hidden: int, decay: float = DEFAULT_DECAY, restarts: int = 4, seed: int = 0,
                max_evaluations: int = 400) -> Network:
    """The network with `hidden` tanh units that best fits pattern vectors Y (n, 39; a countermovement
    jump's 52) at inputs X (n, 2): the best of `restarts` Levenberg-Marquardt fits from random starts."""
    motion = motion_of(Y)
    problem = _Projection(hidden, _scale_inputs(X, motion), scale_outputs(Y), decay, motion)
    rng = np.random.default_rng(seed)
    best = None
    with threadpool_limits(limits=1):  # small matrices: threads cost more than they save
        for _ in range(restarts):
            res = least_squares(problem.fun, _initial_theta(hidden, rng), jac=problem.jac, method="lm",
                                max_nfev=max_evaluations)
            if best is None or res.cost < best.cost:
                best = res
    net = problem.network(best.x)
    net.meta = {"training": {"hidden": hidden, "decay": decay, "restarts": restarts, "seed": seed,
                             "rmse_train": rmse(net, X, Y), "samples": len(problem.U)}}
    return net


def rmse(net: Network, X, Y) -> float:
    """Root mean squared error of the network's clipped outputs, normalised (fractions of each
    parameter's range)."""
    return float(np.sqrt(np.mean((np.clip(net.outputs(X), 0.0, 1.0) - scale_outputs(Y)) ** 2)))


def cross_validate(X, Y, hidden_sizes, folds: int = 5, seed: int = 0, **fit_options) -> dict[int, dict]:
    """Per hidden size: the mean training and held-out RMSE over `folds` random folds of the samples."""
    X, Y = np.asarray(X, float), np.asarray(Y, float)
    order = np.random.default_rng(seed).permutation(len(X))
    parts = np.array_split(order, folds)
    out = {}
    for hidden in hidden_sizes:
        train_err, held_err = [], []
        for k, held in enumerate(parts):
            keep = np.setdiff1d(order, held)
            net = fit_network(X[keep], Y[keep], hidden, seed=seed + k, **fit_options)
            train_err.append(rmse(net, X[keep], Y[keep]))
            held_err.append(rmse(net, X[held], Y[held]))
        out[hidden] = {"rmse_train": float(np.mean(train_err)), "rmse_heldout": float(np.mean(held_err))}
    return out
