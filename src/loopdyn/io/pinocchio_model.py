"""A :class:`~loopdyn.Mechanism` from a Pinocchio model and its loop-closure constraint models.

Pinocchio's parsers (URDF, MJCF) do the reading; this module translates what they built:

* joint ``j`` on its parent ``λ(j)``: frame ``j`` placed by ``λ(j)_T_j = placement_j * motion_j(q)``
  (eq. 4), the motion made by the joint vocabulary (revolute, prismatic, spherical, free);
* the inertia of joint ``j``'s body (mass, centre of mass and central inertia in frame ``j``): a body;
* a 3-D closure (point anchor, ``CONTACT_3D``): a loop between two frames at the anchors that
  keeps the position of one in the other's components (a spherical joint's rows, written so that
  a planar loop's out-of-plane row vanishes identically); a 6-D one (frame anchor, ``CONTACT_6D``): a loop closed by a fixed joint;
* gravity, joint damping (``model.damping``) and rotor inertia (``model.armature``) of the
  one-coordinate joints.

Coordinates differ from Pinocchio's where a joint has a quaternion: a spherical joint takes the
angles z, y, x (``R = R_z R_y R_x``), a free joint the base-frame translation and the same
angles, and the speeds are their rates (``u = q̇``), where Pinocchio's are body twists.
Pinocchio is imported only when a function here is called (the ``import`` extra).
"""
from __future__ import annotations

import re

import numpy as np
import sympy as sp

from ..errors import ModelError
from ..mechanism import BASE, Mechanism
from ..transforms import Transform, trans

_REVOLUTE = {"JointModelRX": "x", "JointModelRY": "y", "JointModelRZ": "z",
             "JointModelRUBX": "x", "JointModelRUBY": "y", "JointModelRUBZ": "z"}
_PRISMATIC = {"JointModelPX": "x", "JointModelPY": "y", "JointModelPZ": "z"}
_CLOSURE = {"PointAnchorConstraintModel": "spherical", "FrameAnchorConstraintModel": "fixed",
            "CONTACT_3D": "spherical", "CONTACT_6D": "fixed"}


def identifier(name: str) -> str:
    """A model name (``left-hip-roll``) as a loopdyn identifier (``left_hip_roll``)."""
    out = re.sub(r"\W", "_", name)
    return out if out and not out[0].isdigit() else f"j_{out}"


def _number(x: float):
    """A float as an exact integer when it is one (shorter expressions), else a SymPy Float."""
    return sp.Integer(int(x)) if float(x).is_integer() else sp.Float(float(x), 17)


def placement_transform(M) -> Transform:
    """``T`` of a Pinocchio ``SE3``: the translation, then the rotation (omitted when it is I)."""
    p = [_number(c) for c in np.asarray(M.translation)]
    R = np.asarray(M.rotation)
    if np.allclose(R, np.eye(3), atol=1e-15, rtol=0):
        return trans(*p)
    return trans(*p) * Transform.from_matrix(sp.Matrix(3, 3, [_number(c) for c in R.ravel()]))


def _joint_kind(jm) -> tuple:
    """``(kind, axis)`` of a Pinocchio joint model in loopdyn's joint vocabulary."""
    short = jm.shortname()
    if short in _REVOLUTE:
        return "revolute", _REVOLUTE[short]
    if short in _PRISMATIC:
        return "prismatic", _PRISMATIC[short]
    if short in ("JointModelRevoluteUnaligned", "JointModelRUBUnaligned"):
        return "revolute", tuple(_number(c) for c in np.asarray(jm.extract().axis))
    if short == "JointModelPrismaticUnaligned":
        return "prismatic", tuple(_number(c) for c in np.asarray(jm.extract().axis))
    if short in ("JointModelSpherical", "JointModelSphericalZYX"):
        return "spherical", None
    if short == "JointModelFreeFlyer":
        return "free", None
    raise ModelError(f"joint {jm.shortname()}: no loopdyn joint for this Pinocchio joint type "
                     "(revolute, prismatic, spherical and free ones are imported)")


def zyx_angles(R) -> list:
    """Angles ``(a, b, c)`` with ``R = R_z(a) R_y(b) R_x(c)`` (the spherical joint's coordinates)."""
    R = np.asarray(R)
    return [float(np.arctan2(R[1, 0], R[0, 0])), float(np.arcsin(np.clip(-R[2, 0], -1, 1))),
            float(np.arctan2(R[2, 1], R[2, 2]))]


def _quaternion_matrix(x, y, z, w) -> np.ndarray:
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def joint_guess(kind: str, qj) -> list:
    """loopdyn's coordinates of one joint from Pinocchio's ``q`` entries ``qj`` (quaternions x, y, z, w)."""
    qj = [float(c) for c in qj]
    if kind == "spherical":
        return zyx_angles(_quaternion_matrix(*qj)) if len(qj) == 4 else qj
    if kind == "free":
        return qj[:3] + zyx_angles(_quaternion_matrix(*qj[3:]))
    return qj[:1] if len(qj) == 1 else [float(np.arctan2(qj[1], qj[0]))]   # unbounded revolute: cos, sin


def _reference(model) -> np.ndarray | None:
    """MJCF's ``qpos0`` (where the closures were measured), if the parser kept it."""
    for kv in model.referenceConfigurations:
        if kv.key() == "qpos0":
            return np.asarray(kv.data())
    return None


def _joint_terms(m: Mechanism, model, j: int, syms, what: str) -> None:
    """Damping and armature of joint ``j``: loads on its coordinate when it has one."""
    jm = model.joints[j]
    sl = slice(jm.idx_v, jm.idx_v + jm.nv)
    damping, armature = np.asarray(model.damping)[sl], np.asarray(model.armature)[sl]
    if len(syms) == 1:
        if damping[0]:
            m.joint_damper(syms[0], _number(damping[0]), name=f"damper_{syms[0]}")
        if armature[0]:
            m.armature(syms[0], _number(armature[0]), name=f"armature_{syms[0]}")
    elif np.any(damping) or np.any(armature):
        raise ModelError(f"{what}: damping {damping.tolist()} or armature {armature.tolist()} on a joint of "
                         f"{len(syms)} coordinates is not imported (only on one-coordinate joints)")


def _add_joint(m: Mechanism, model, j: int, frames: list, actuated: set, qref) -> None:
    jm, name = model.joints[j], identifier(model.names[j])
    kind, axis = _joint_kind(jm)
    parent = frames[model.parents[j]]
    role = "actuator" if model.names[j] in actuated else None
    guess = None if qref is None else joint_guess(kind, qref[jm.idx_q:jm.idx_q + jm.nq])
    syms = m.joint(kind, name, parent, axis, placement_transform(model.jointPlacements[j]), role=role,
                   guess=guess if guess is None or len(guess) > 1 else guess[0])
    syms = syms if isinstance(syms, tuple) else (syms,)
    _joint_terms(m, model, j, syms, f"joint {model.names[j]!r}")
    if role:
        for s in syms:
            m.actuator(f"tau_{s}", joint=s)
    frames.append(name)


def _add_fixed_root(m: Mechanism, model, j: int, frames: list) -> None:
    """A free root joint held at its placement: a fixed frame, no coordinates."""
    name = identifier(model.names[j])
    m.frame(name, frames[model.parents[j]], placement_transform(model.jointPlacements[j]))
    frames.append(name)


def _add_body(m: Mechanism, model, j: int, frame: str) -> None:
    Y = model.inertias[j]
    if Y.mass == 0 and not np.any(Y.inertia):
        return
    I = np.asarray(Y.inertia)
    m.body(frame, frame, _number(Y.mass), [_number(c) for c in np.asarray(Y.lever)],
           sp.Matrix(3, 3, [_number(c) for c in ((I + I.T) / 2).ravel()]))


def _closure_kind(c) -> str:
    key = type(c).__name__
    if key not in _CLOSURE and hasattr(c, "type"):
        key = str(c.type).rsplit(".", 1)[-1]
    if key not in _CLOSURE:
        raise ModelError(f"closure {getattr(c, 'name', '') or key!r}: a {key} is not a 3-D or 6-D "
                         "closure (point or frame anchor)")
    return _CLOSURE[key]


def _add_closure(m: Mechanism, c, k: int, frames: list) -> None:
    """Frames at the two anchors on their joints' frames, closed by a spherical or fixed joint."""
    kind = _closure_kind(c)
    label = identifier(getattr(c, "name", "") or f"closure{k}")
    label = label if label not in m.frames and f"{label}_a" not in m.frames else f"{label}{k}"
    a = m.frame(f"{label}_a", frames[c.joint1_id], placement_transform(c.joint1_placement))
    b = m.frame(f"{label}_b", frames[c.joint2_id], placement_transform(c.joint2_placement))
    if kind == "spherical":     # b's origin in a's components: rows that vanish identically in a planar loop
        m.loop(a, b, ["a.x", "a.y", "a.z"], name=label)   # are dropped, not chosen at random (base x, y, z)
    else:
        m.loop(a, b, name=label, joint=kind)


def from_pinocchio(model, constraint_models=(), *, fix_base: bool = False, actuated=(), exclude=(),
                   name: str | None = None) -> Mechanism:
    """The :class:`Mechanism` of a Pinocchio ``model`` with its loop closures.

    ``constraint_models``: point-anchor (3-D) and frame-anchor (6-D) constraint models, or the
    legacy ``RigidConstraintModel`` of type ``CONTACT_3D`` / ``CONTACT_6D``.  ``fix_base``: a free
    root joint becomes a fixed frame at its placement (the base held at the origin).
    ``actuated``: names of Pinocchio joints whose coordinates are actuators, with an input
    ``tau_<coordinate>`` along each.  ``exclude``: names of joints left out with their subtrees
    (and the closures that reach them), e.g. to study one leg.  The coordinates' guesses are the
    reference configuration ``qpos0`` when the parser gave one (MJCF: where ``connect`` anchors
    were measured), else zero.  Frames are named after the joints, bodies after their
    frames, coordinates as the joint vocabulary names them (``free_1 … free_6`` for several).
    """
    actuated, exclude = set(actuated), set(exclude)
    unknown = (actuated | exclude) - set(model.names)
    if unknown:
        raise ModelError(f"joints {sorted(unknown)} are not in model {model.name!r} "
                         f"(joints: {', '.join(list(model.names)[1:])})")
    m = Mechanism(identifier(name or model.name or "imported"))
    m.description = f"imported from the Pinocchio model {model.name!r}"
    frames, qref = [BASE], _reference(model)
    for j in range(1, model.njoints):
        if model.names[j] in exclude or frames[model.parents[j]] is None:
            frames.append(None)                 # left out with its subtree
            continue
        root_free = model.parents[j] == 0 and model.joints[j].shortname() == "JointModelFreeFlyer"
        if fix_base and root_free:
            _add_fixed_root(m, model, j, frames)
        else:
            _add_joint(m, model, j, frames, actuated, qref)
        _add_body(m, model, j, frames[j])
    for k, c in enumerate(constraint_models):
        if frames[c.joint1_id] is not None and frames[c.joint2_id] is not None:
            _add_closure(m, c, k, frames)
    g = np.asarray(model.gravity.linear)
    if np.any(g):
        m.gravity([_number(c) for c in g])
    return m
