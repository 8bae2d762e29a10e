"""A :class:`~loopdyn.Mechanism` from a Pinocchio model and its loop closures.

Pinocchio's parsers (URDF, MJCF) do the reading; this module translates what they built:

* joint ``j`` on its parent ``λ(j)``: frame ``j`` placed by ``λ(j)_T_j = placement_j * motion_j(q)``
  (eq. 4), the motion made by the joint vocabulary (revolute, prismatic, spherical, free);
* the inertia of joint ``j``'s body (mass, centre of mass and central inertia in frame ``j``): a body;
* a 3-D closure (point anchor, ``CONTACT_3D``): a loop between two frames at the anchors that
  keeps the position of one in the other's components (a spherical joint's rows, written so that
  a planar loop's out-of-plane row vanishes identically); a 6-D one (frame anchor,
  ``CONTACT_6D``): a loop closed by a fixed joint;
* closures named by frames (``closures=[("link_a", "link_b", "revolute"), …]``, what a URDF
  cannot hold): a loop closed by that joint between the two Pinocchio frames (links, fixed
  joints, joints), in the vocabulary of :meth:`~loopdyn.Mechanism.loop`;
* gravity, joint damping (``model.damping``) and rotor inertia (``model.armature``): loads on
  the one-coordinate joints, damping of a ball joint (the same on its three speeds) a rotary
  damper on its frame.

Names and coordinates follow :mod:`loopdyn.io.imported`.  Pinocchio is imported only when a
function here is called (the ``import`` extra).
"""
from __future__ import annotations

import numpy as np

from ..errors import ModelError
from ..mechanism import BASE, Mechanism
from . import imported
from .imported import identifier, number

_REVOLUTE = {"JointModelRX": "x", "JointModelRY": "y", "JointModelRZ": "z",
             "JointModelRUBX": "x", "JointModelRUBY": "y", "JointModelRUBZ": "z"}
_PRISMATIC = {"JointModelPX": "x", "JointModelPY": "y", "JointModelPZ": "z"}
_ANCHORS = {"PointAnchorConstraintModel": "spherical", "FrameAnchorConstraintModel": "fixed",
            "CONTACT_3D": "spherical", "CONTACT_6D": "fixed"}


def _pinocchio():
    try:
        import pinocchio
    except ImportError:
        raise ModelError("importing MJCF and URDF files through Pinocchio needs it: pip install 'loopdyn[import]'") \
            from None
    return pinocchio


def joint_kind(jm) -> tuple:
    """``(kind, axis)`` of a Pinocchio joint model in loopdyn's joint vocabulary."""
    short = jm.shortname()
    if short in _REVOLUTE:
        return "revolute", _REVOLUTE[short]
    if short in _PRISMATIC:
        return "prismatic", _PRISMATIC[short]
    if short in ("JointModelRevoluteUnaligned", "JointModelRUBUnaligned"):
        return "revolute", tuple(number(c) for c in np.asarray(jm.extract().axis))
    if short == "JointModelPrismaticUnaligned":
        return "prismatic", tuple(number(c) for c in np.asarray(jm.extract().axis))
    if short in ("JointModelSpherical", "JointModelSphericalZYX"):
        return "spherical", None
    if short == "JointModelFreeFlyer":
        return "free", None
    raise ModelError(f"joint type {short}: no loopdyn joint for it (revolute, prismatic, spherical and free "
                     "joints are imported)")


def joint_guess(kind: str, qj) -> list:
    """loopdyn's coordinates of one joint from Pinocchio's ``q`` entries ``qj`` (quaternions x, y, z, w)."""
    qj = [float(c) for c in qj]
    if kind == "spherical":
        return imported.zyx_angles(imported.quaternion_matrix(qj[3], *qj[:3])) if len(qj) == 4 else qj
    if kind == "free":
        return qj[:3] + imported.zyx_angles(imported.quaternion_matrix(qj[6], *qj[3:6]))
    return qj[:1] if len(qj) == 1 else [float(np.arctan2(qj[1], qj[0]))]   # unbounded revolute: cos, sin


def _reference(model) -> np.ndarray | None:
    """MJCF's ``qpos0`` (where the closures were measured), if the parser kept it."""
    for kv in model.referenceConfigurations:
        if kv.key() == "qpos0":
            return np.asarray(kv.data())
    return None


def _joint_terms(m: Mechanism, model, j: int, syms, frame: str) -> None:
    """Damping and armature of joint ``j`` as loads on its coordinates."""
    jm = model.joints[j]
    sl = slice(jm.idx_v, jm.idx_v + jm.nv)
    damping, armature = np.asarray(model.damping)[sl], np.asarray(model.armature)[sl]
    if len(syms) == 1:
        if damping[0]:
            m.joint_damper(syms[0], number(damping[0]), name=f"damper_{syms[0]}")
        if armature[0]:
            m.armature(syms[0], number(armature[0]), name=f"armature_{syms[0]}")
        return
    if len(syms) == 3 and np.all(damping == damping[0]) and not np.any(armature):   # a ball joint
        if damping[0]:
            m.rotary_damper(frame, number(damping[0]), name=f"damper_{frame}")
        return
    if np.any(damping) or np.any(armature):
        raise ModelError(f"joint {model.names[j]!r}: damping {damping.tolist()} or armature {armature.tolist()} on "
                         f"a joint of {len(syms)} coordinates is not imported (a ball joint's damping, the same "
                         "on its three speeds, and one-coordinate joints' are)")


def _add_joint(m: Mechanism, model, j: int, frames: list, actuated: set, qref, guesses: dict) -> None:
    jm, name = model.joints[j], identifier(model.names[j])
    try:
        kind, axis = joint_kind(jm)
    except ModelError as exc:
        raise ModelError(f"joint {model.names[j]!r}: {exc}") from None
    role = "actuator" if model.names[j] in actuated else None
    guess = None if qref is None else joint_guess(kind, qref[jm.idx_q:jm.idx_q + jm.nq])
    if model.names[j] in guesses:
        guess = list(np.atleast_1d(np.asarray(guesses[model.names[j]], dtype=float)))
    P = model.jointPlacements[j]
    syms = m.joint(kind, name, frames[model.parents[j]], axis, imported.placement(P.translation, P.rotation),
                   role=role, guess=guess if guess is None or len(guess) > 1 else guess[0])
    syms = syms if isinstance(syms, tuple) else (syms,)
    _joint_terms(m, model, j, syms, name)
    if role:
        for s in syms:
            m.actuator(f"tau_{s}", joint=s)
    frames.append(name)


def _add_fixed_root(m: Mechanism, model, j: int, frames: list) -> None:
    """A free root joint held at its placement: a fixed frame, no coordinates."""
    name = identifier(model.names[j])
    P = model.jointPlacements[j]
    m.frame(name, frames[model.parents[j]], imported.placement(P.translation, P.rotation))
    frames.append(name)


def _add_body(m: Mechanism, model, j: int, frame: str) -> None:
    Y = model.inertias[j]
    imported.add_body(m, frame, frame, float(Y.mass), np.asarray(Y.lever), np.asarray(Y.inertia))


def _anchor_kind(c) -> str:
    key = type(c).__name__
    if key not in _ANCHORS and hasattr(c, "type"):
        key = str(c.type).rsplit(".", 1)[-1]
    if key not in _ANCHORS:
        raise ModelError(f"closure {getattr(c, 'name', '') or key!r}: a {key} is not a 3-D or 6-D "
                         "closure (point or frame anchor)")
    return _ANCHORS[key]


def _add_anchor(m: Mechanism, c, k: int, frames: list) -> None:
    """A Pinocchio constraint model: frames at its two anchors, closed by a spherical or fixed joint."""
    kind = _anchor_kind(c)
    A, B = c.joint1_placement, c.joint2_placement
    imported.add_closure(m, imported.closure_label(m, getattr(c, "name", ""), k),
                         (frames[c.joint1_id], imported.placement(A.translation, A.rotation)),
                         (frames[c.joint2_id], imported.placement(B.translation, B.rotation)), kind)


def _closure_spec(spec, k: int) -> dict:
    """A closure given as ``(a, b)``, ``(a, b, joint)`` or ``{"a":, "b":, "joint":, "axis":, "name":}``."""
    if isinstance(spec, dict):
        unknown = set(spec) - {"a", "b", "joint", "axis", "name"}
        if unknown or not {"a", "b"} <= set(spec):
            raise ModelError(f"closure {k}: keys a, b (frames) and optionally joint, axis, name; got {sorted(spec)}")
        return {"joint": "spherical", "axis": None, "name": None, **spec}
    if isinstance(spec, (tuple, list)) and len(spec) in (2, 3) and all(isinstance(s, str) for s in spec):
        return {"a": spec[0], "b": spec[1], "joint": spec[2] if len(spec) == 3 else "spherical", "axis": None,
                "name": None}
    raise ModelError(f"closure {k}: expected (frame_a, frame_b, joint) or a dict, got {spec!r}")


def _frame_anchor(m: Mechanism, model, name: str, frames: list, what: str) -> tuple:
    """``(loopdyn frame, placement)`` of a Pinocchio frame (a link, a fixed joint, a joint) by name."""
    if not model.existFrame(name):
        known = [f.name for f in model.frames if f.name != "universe"]
        raise ModelError(f"{what}: frame {name!r} is not in model {model.name!r} (frames: {', '.join(known)})")
    f = model.frames[model.getFrameId(name)]
    if frames[f.parentJoint] is None:
        raise ModelError(f"{what}: frame {name!r} is on a joint left out by exclude=")
    return frames[f.parentJoint], imported.placement(f.placement.translation, f.placement.rotation)


def _add_named_closure(m: Mechanism, model, spec, k: int, frames: list) -> None:
    c = _closure_spec(spec, k)
    label = imported.closure_label(m, c["name"] or f"{c['a']}_{c['b']}", k)
    imported.add_closure(m, label, _frame_anchor(m, model, c["a"], frames, f"closure {label!r}"),
                         _frame_anchor(m, model, c["b"], frames, f"closure {label!r}"), c["joint"], c["axis"])


def from_pinocchio(model, constraint_models=(), *, closures=(), fix_base: bool = False, actuated=(), exclude=(),
                   guess=None, name: str | None = None) -> Mechanism:
    """The :class:`Mechanism` of a Pinocchio ``model`` with its loop closures.

    ``constraint_models``: point-anchor (3-D) and frame-anchor (6-D) constraint models, or the
    legacy ``RigidConstraintModel`` of type ``CONTACT_3D`` / ``CONTACT_6D``.  ``closures``: loops
    between Pinocchio frames named ``(frame_a, frame_b, joint)`` — a link, a fixed joint or a
    joint, ``joint`` one of 'spherical' (default), 'revolute', 'universal', 'cylindrical',
    'prismatic', 'planar', 'fixed' — or dicts ``{"a", "b", "joint", "axis", "name"}``; the two
    frames must coincide where the mechanism is assembled, their axes as the joint says.
    ``fix_base``: a free root joint becomes a fixed frame at its placement (the base held at the
    origin).  ``actuated``: names of Pinocchio joints whose coordinates are actuators, with an
    input ``tau_<coordinate>`` along each.  ``exclude``: names of joints left out with their
    subtrees (and the closures that reach them), e.g. to study one leg.  The coordinates'
    guesses are the reference configuration ``qpos0`` when the parser gave one (MJCF: where
    ``connect`` anchors were measured), else zero, and ``guess`` {joint name: value(s)} overrides
    them (a URDF has no reference configuration: give one near an assembled configuration).
    """
    actuated, exclude, guess = set(actuated), set(exclude), dict(guess or {})
    unknown = (actuated | exclude | set(guess)) - set(model.names)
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
            _add_joint(m, model, j, frames, actuated, qref, guess)
        _add_body(m, model, j, frames[j])
    for k, c in enumerate(constraint_models):
        if frames[c.joint1_id] is not None and frames[c.joint2_id] is not None:
            _add_anchor(m, c, k, frames)
    for k, spec in enumerate(closures):
        _add_named_closure(m, model, spec, k, frames)
    g = np.asarray(model.gravity.linear)
    if np.any(g):
        m.gravity([number(c) for c in g])
    return m
