"""The jump model: body data files in this folder and the one builder that turns them into MuJoCo.

    from jumpsim.model import build
    model = build()            # mujoco.MjModel with the jumpsim.body plugin
    info = describe()          # segments, DOFs, muscles, total mass (the `jumpsim model --json` view)

Nothing else in the package knows the body's numbers; they live in body.toml, muscles.toml,
contact.toml and muscle_paths.json.
"""
from jumpsim.model.builder import (
    GROUPS, LEG_DOFS, SIDES, BodyOutputs, ModelError, body_outputs, body_weight_n, build, contact_bodies, describe,
    mjcf, muscle_names, timestep_default,
)
from jumpsim.model.scratch import scratch_data

__all__ = ["GROUPS", "LEG_DOFS", "SIDES", "BodyOutputs", "ModelError", "body_outputs", "body_weight_n", "build",
           "contact_bodies", "describe", "mjcf", "muscle_names", "scratch_data", "timestep_default"]
