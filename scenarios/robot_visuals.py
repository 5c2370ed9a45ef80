"""The URDF visuals of a catalogue robot as a Pinocchio ``GeometryModel`` (for ``hqp replay``).

The kinematic model of :func:`hqp.robots.load` keeps no geometry; this module reads the same
URDF files again with ``pin.buildGeomFromUrdf`` and, for an arm mounted from another URDF
(docs/robots.md), assembles the geometry exactly as :func:`hqp.robots.build_uvms` assembles
the joints (locked joints removed, arm universe hung at ``vTb·(universe_T_base)⁻¹``), so the
geometry's parent joints are the joints of ``model.pin_model``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
from hqp.robots.builder import VEHICLE_FRAME, _universe_placement
from hqp.robots.catalog import ARMS, VEHICLES

import hqp


def _package_dirs(urdf: Path) -> list[str]:
    """``package://example-robot-data/...`` resolves under ``<prefix>/share``: the folder four
    levels above ``share/example-robot-data/robots/<robot>/urdf/<file>``."""
    return [str(urdf.parents[4])] if len(urdf.parents) > 4 else []


def visual_model(model) -> pin.GeometryModel:
    """Visual geometry of ``model`` (a :class:`hqp.robots.UVMSModel` from the catalogue)."""
    vehicle, _, arm = model.name.partition("-")
    vspec = VEHICLES[vehicle]
    if not arm:  # the shipped vehicle + MARIS URDF
        return pin.buildGeomFromUrdf(model.pin_model, str(vspec.urdf_path()), pin.VISUAL)
    spec = ARMS[arm]
    vehicle_urdf = str(vspec.vehicle_urdf_path())
    vehicle_model = pin.buildModelFromUrdf(vehicle_urdf, pin.JointModelFreeFlyer())
    vehicle_geom = pin.buildGeomFromUrdf(vehicle_model, vehicle_urdf, pin.VISUAL)
    urdf = spec.urdf()
    arm_model = pin.buildModelFromUrdf(str(urdf))
    arm_geom = pin.buildGeomFromUrdf(
        arm_model, str(urdf), pin.VISUAL, package_dirs=_package_dirs(urdf)
    )
    if spec.locked_joints:
        q_ref = pin.neutral(arm_model)
        values = spec.locked_values or [0.0] * len(spec.locked_joints)
        for joint, value in zip(spec.locked_joints, values, strict=True):
            q_ref[arm_model.joints[arm_model.getJointId(joint)].idx_q] = value
        ids = [arm_model.getJointId(j) for j in spec.locked_joints]
        arm_model, arm_geom = pin.buildReducedModel(arm_model, arm_geom, ids, q_ref)
    base = arm_model.getFrameId(spec.base_frame)
    aMb = pin.SE3(np.asarray(vspec.vTb, float)) * _universe_placement(arm_model, base).inverse()
    vid = vehicle_model.getFrameId(VEHICLE_FRAME)
    combined, geom = pin.appendModel(vehicle_model, arm_model, vehicle_geom, arm_geom, vid, aMb)
    if combined.nv != model.pin_model.nv:  # pragma: no cover - same construction as build_uvms
        raise hqp.ConfigurationError(f"{model.name}: visual model does not match the kinematics")
    return geom
