"""A synthetic trajectory for the tests of measures and scores: known events, no simulation."""
import numpy as np

from jumpsim.metrics import OFF_SAGITTAL_DOFS
from jumpsim.model import build


class FakeJump:
    """A synthetic trajectory: the feet leave the ground at sample k with vertical BCM velocity v."""

    def __init__(self, v, k=150, n=200, dt=0.001, activation=0.5, top=0.9, twist_deg=0.0, spin=0.0, dip=0.0):
        self.time, self.timestep, self.gravity, self.body_weight_n = np.arange(n) * dt, dt, 9.81, 700.0
        self.motion = "sj"
        self.grf = np.zeros((n, 2, 3))
        self.grf[:k if k is not None else n, :, 2] = 400.0
        self.bcm_vel = np.zeros((n, 3))
        self.bcm_pos = np.zeros((n, 3))
        self.bcm_pos[:, 2] = np.linspace(0.7, top, n)
        if dip:
            self.bcm_pos[1:k - 1, 2] = 0.7 - dip  # it sinks by `dip` (m) at once and rises to take off
        if k is not None:
            self.bcm_vel[max(k - 1, 0):k + 1, 2] = v  # at the samples around the take-off instant
        self.activation = np.full((n, build().nu), activation)
        self.qpos = np.zeros((n, build().nq))
        self.qpos[:, 3] = 1.0  # upright
        self.qpos[:, self.twist_adr()] = np.radians(twist_deg) * np.clip(np.linspace(0.0, 2.0, n), 0.0, 1.0)[:, None]
        self.qvel = np.zeros((n, build().nv))
        self.qvel[:, 4] = spin  # the whole body turning rigidly about the lateral axis (rad/s)
        self.muscle_force = np.zeros((n, build().nu))  # slack muscles
        self.muscle_moment = np.zeros((n, build().nv))  # and no joint moments

    @staticmethod
    def twist_adr():
        """qpos addresses of the off-sagittal DOFs (hip adduction, hip rotation, subtalar; both legs)."""
        model = build()
        return [model.jnt_qposadr[model.joint(f"{d}_{s}").id] for d in OFF_SAGITTAL_DOFS for s in "lr"]
