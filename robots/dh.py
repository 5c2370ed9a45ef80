"""Standard Denavit–Hartenberg chains and their translation into URDF.

A standard DH row ``(d, a, α)`` with joint variable ``θ = q_i`` gives the transform from frame
``i−1`` to frame ``i``::

    (i−1)T(i) = Rz(θ) · Tz(d) · Tx(a) · Rx(α)

so joint ``i`` turns about ``z_(i−1)`` and the flange is frame ``n``. Lengths are in metres,
angles in radians.

URDF puts a joint's axis in the *child* link frame and a joint's fixed offset in the parent
link frame, so the chain is cut differently from DH: the URDF link ``i`` is DH frame ``i−1``
turned by ``θ_i`` (joint ``i`` has axis ``z`` and an origin equal to the constant part
``Tz(d)·Tx(a)·Rx(α)`` of row ``i−1``; identity for the first joint), and a fixed joint carries
the constant part of the last row to the ``flange`` link. The kinematics are identical.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np

from .errors import ShapeError
from .transforms import matrix_to_rpy


@dataclass(frozen=True)
class DHRow:
    """One standard DH row: ``d`` (m, along z), ``a`` (m, along x), ``alpha`` (rad, about x)."""

    d: float
    a: float
    alpha: float

    def constant_transform(self) -> np.ndarray:
        """``Tz(d) · Tx(a) · Rx(α)`` (4×4), the part of the row that does not depend on ``θ``."""
        ca, sa = math.cos(self.alpha), math.sin(self.alpha)
        return np.array(
            [
                [1.0, 0.0, 0.0, self.a],
                [0.0, ca, -sa, 0.0],
                [0.0, sa, ca, self.d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )

    def transform(self, theta: float) -> np.ndarray:
        """``Rz(θ) · Tz(d) · Tx(a) · Rx(α)`` (4×4)."""
        ct, st = math.cos(theta), math.sin(theta)
        rz = np.array([[ct, -st, 0.0, 0.0], [st, ct, 0.0, 0.0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])
        return rz @ self.constant_transform()


#: The 7-joint MARIS arm (docs/robots.md), standard DH, θ_i = q_i with no offsets.
MARIS_DH: tuple[DHRow, ...] = (
    DHRow(0.283, 0.0, -math.pi / 2),
    DHRow(0.0, 0.0, math.pi / 2),
    DHRow(0.4315, -0.1455, -math.pi / 2),
    DHRow(0.0, 0.0, math.pi / 2),
    DHRow(0.42, 0.0, -math.pi / 2),
    DHRow(0.0, 0.0, math.pi / 2),
    DHRow(0.132, 0.0, 0.0),
)


def dh_forward(rows: Sequence[DHRow], q: Sequence[float]) -> np.ndarray:
    """Flange pose ``bTe`` (4×4) of a DH chain at joint angles ``q`` (rad): the product of rows.

    A plain reference implementation, used to check the URDF translation (not on the hot path).
    """
    if len(q) != len(rows):
        raise ShapeError(f"expected {len(rows)} joint values, got {len(q)}")
    T = np.eye(4)
    for row, theta in zip(rows, q, strict=True):
        T = T @ row.transform(float(theta))
    return T


# ---------------------------------------------------------------------------------------------
# URDF text generation


def fmt_float(x: float) -> str:
    # repr of a float round-trips exactly; normalise -0.0 so the files stay diff-friendly
    x = float(x)
    return "0" if x == 0.0 else repr(x)


def origin_xml(T: np.ndarray) -> str:
    """``<origin xyz=… rpy=…/>`` of a 4×4 transform (URDF rpy is ``Rz(yaw)Ry(pitch)Rx(roll)``)."""
    rpy = matrix_to_rpy(T[:3, :3])
    xyz = " ".join(fmt_float(v) for v in T[:3, 3])
    return f'<origin xyz="{xyz}" rpy="{" ".join(fmt_float(v) for v in rpy)}"/>'


def _cylinder_visual(
    start: np.ndarray, end: np.ndarray, radius: float, material: str
) -> str | None:
    """A cylinder between two points of the link frame (None for a zero-length segment)."""
    seg = np.asarray(end, float) - np.asarray(start, float)
    length = float(np.linalg.norm(seg))
    if length < 1e-9:
        return None
    # URDF cylinders lie along their local z: rotate z onto the segment direction
    z = seg / length
    # (helper y gives the identity for a segment along +z, keeping the common case readable)
    helper = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = (np.asarray(start, float) + np.asarray(end, float)) / 2
    return (
        f"    <visual>{origin_xml(T)}"
        f'<geometry><cylinder radius="{fmt_float(radius)}" '
        f'length="{fmt_float(length)}"/></geometry>'
        f'<material name="{material}"/></visual>'
    )


def _link_xml(name: str, visuals: Sequence[str | None]) -> str:
    body = "\n".join(v for v in visuals if v)
    if not body:
        return f"  <link name={quoteattr(name)}/>"
    return f"  <link name={quoteattr(name)}>\n{body}\n  </link>"


def fixed_joint_xml(name: str, parent: str, child: str, T: np.ndarray) -> str:
    return (
        f'  <joint name={quoteattr(name)} type="fixed">{origin_xml(T)}'
        f"<parent link={quoteattr(parent)}/><child link={quoteattr(child)}/></joint>"
    )


MATERIALS_XML = (
    '  <material name="arm_grey"><color rgba="0.7 0.7 0.72 1"/></material>\n'
    '  <material name="arm_orange"><color rgba="0.95 0.55 0.1 1"/></material>\n'
    '  <material name="hull_yellow"><color rgba="0.95 0.85 0.2 1"/></material>'
)


def _joint_xml(
    prefix: str, i: int, parent: str, link: str, offset: np.ndarray, limits, nominal
) -> str:
    """Revolute joint ``{prefix}joint{i}`` about z, at ``offset`` in ``parent``."""
    lower, upper = limits
    effort, velocity = nominal
    return (
        f'  <joint name="{prefix}joint{i}" type="revolute">{origin_xml(offset)}'
        f'<parent link={quoteattr(parent)}/><child link={quoteattr(link)}/><axis xyz="0 0 1"/>'
        f'<limit lower="{fmt_float(lower)}" upper="{fmt_float(upper)}" '
        f'effort="{fmt_float(effort)}" velocity="{fmt_float(velocity)}"/></joint>'
    )


def _dh_link_xml(link: str, row: DHRow, link_radius: float) -> str:
    """Link drawn as a joint housing and the two DH offsets ``d`` (along z) and ``a`` (along x)."""
    elbow = np.array([0.0, 0.0, row.d])
    tip = np.array([row.a, 0.0, row.d])
    visuals = [
        _cylinder_visual(np.array([0, 0, -0.06]), np.array([0, 0, 0.06]), 0.065, "arm_orange"),
        _cylinder_visual(np.zeros(3), elbow, link_radius, "arm_grey"),
        _cylinder_visual(elbow, tip, link_radius, "arm_grey"),
    ]
    return _link_xml(link, visuals)


def _end_xml(parent: str, offset: np.ndarray, flange_link: str, tool_link, eTt) -> list[str]:
    """The flange (DH frame n, fixed at ``offset`` in ``parent``) and the optional tool."""
    flange = [_cylinder_visual(np.array([0, 0, -0.02]), np.zeros(3), 0.04, "arm_orange")]
    parts = [
        _link_xml(flange_link, flange),
        fixed_joint_xml(f"{flange_link}_joint", parent, flange_link, offset),
    ]
    if tool_link is not None:
        eTt_ = np.eye(4) if eTt is None else np.asarray(eTt, float)
        parts.append(_link_xml(tool_link, []))
        parts.append(fixed_joint_xml(f"{tool_link}_joint", flange_link, tool_link, eTt_))
    return parts


def dh_chain_xml(
    rows: Sequence[DHRow],
    lower: Sequence[float] | np.ndarray,
    upper: Sequence[float] | np.ndarray,
    *,
    prefix: str = "arm_",
    base_link: str | None = None,
    flange_link: str = "flange",
    tool_link: str | None = "tool",
    eTt: np.ndarray | None = None,
    effort: float = 100.0,
    velocity: float = 1.0,
    link_radius: float = 0.05,
) -> str:
    """The links and joints (no ``<robot>`` wrapper) of a DH chain, as URDF text.

    Links are ``{base_link}`` (default ``{prefix}base``), ``{prefix}link1..n``, ``flange_link``
    (DH frame ``n``) and, unless ``tool_link`` is None, ``tool_link`` at ``flange · eTt``
    (``eTt = I`` by default). Joints are ``{prefix}joint1..n`` (revolute about z, limits
    ``lower/upper`` in rad), plus fixed ``{flange_link}_joint`` and ``{tool_link}_joint``.
    ``effort`` (N·m) and ``velocity`` (rad/s) are nominal values URDF requires; the project
    does not use them. Visuals: a cylinder per non-zero DH offset and a housing per joint.
    """
    n = len(rows)
    if len(lower) != n or len(upper) != n:
        raise ShapeError(f"need {n} lower and upper limits, got {len(lower)} and {len(upper)}")
    base = base_link or f"{prefix}base"
    housing = _cylinder_visual(np.zeros(3), np.array([0, 0, 0.05]), 0.09, "arm_grey")
    parts: list[str] = [_link_xml(base, [housing])]
    parent, offset = base, np.eye(4)
    for i, row in enumerate(rows, start=1):
        link = f"{prefix}link{i}"
        parts.append(_dh_link_xml(link, row, link_radius))
        limits = (lower[i - 1], upper[i - 1])
        parts.append(_joint_xml(prefix, i, parent, link, offset, limits, (effort, velocity)))
        parent, offset = link, row.constant_transform()
    parts.extend(_end_xml(parent, offset, flange_link, tool_link, eTt))
    return "\n".join(parts)


def dh_to_urdf(
    rows: Sequence[DHRow],
    lower: Sequence[float] | np.ndarray,
    upper: Sequence[float] | np.ndarray,
    *,
    name: str = "dh_arm",
    **chain_options,
) -> str:
    """A complete fixed-base URDF document of a DH chain (see :func:`dh_chain_xml` for options).

    The root link is the arm base ``<b>``; load it with ``pin.buildModelFromUrdf``.
    """
    chain = dh_chain_xml(rows, lower, upper, **chain_options)
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Generated from a standard DH table by robots.dh.dh_to_urdf; "
        "do not edit by hand. -->\n"
        f"<robot name={quoteattr(name)}>\n{MATERIALS_XML}\n{chain}\n</robot>\n"
    )
