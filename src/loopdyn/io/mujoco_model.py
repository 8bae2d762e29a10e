"""MJCF through MuJoCo's own parser and compiler (``mujoco.MjSpec``), both ways.

:func:`from_mujoco` reads a file with MuJoCo, removes what the dynamics does not need and whose
files may be absent (mesh geoms of bodies with an explicit inertial, meshes, textures, height
fields, skins), compiles it and translates the compiled model (defaults, angle units and
orientation conventions all resolved by MuJoCo):

* body ``b`` on its parent: ``T = offset_b Π_j trans(p_j) M_j(q_j) trans(-p_j)`` over its joints in
  order (anchor ``p_j``; ``M_j`` a rotation about the axis by ``q - ref``, a translation along it,
  a ball's rotation or, on a root body, the free motion), one frame per joint named after it and
  one for the body when its last anchor is not its origin;
* the body's inertial (mass, ``ipos``, principal inertia turned by ``iquat``): a body;
* hinge and slide stiffness, damping and armature: a joint spring about ``springref``, a joint
  damper and a rotor inertia; a ball joint's damping (the same on its three speeds): a rotary
  damper;
* ``connect`` equalities (bodies or sites): loops keeping the anchors together; ``weld``: a loop
  closed by a fixed joint at the relative pose MuJoCo measured; ``joint``: the polynomial
  coupling as a constraint; inactive equalities are left out;
* motors (a joint transmission, fixed gain, no bias, no activation dynamics): an input along the
  joint's coordinate, the joint force itself (MuJoCo's ``ctrl`` is it over the gear);
* gravity.

Coordinates and names follow :mod:`loopdyn.io.imported`, as for the files Pinocchio reads.
Joint limits, friction loss and contacts are not part of the description.

:func:`save_mjcf` writes a mechanism as MJCF for viewing it in MuJoCo's viewer.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import sympy as sp

from ..errors import ModelError
from ..mechanism import BASE, Mechanism
from ..transforms import Transform, trans
from . import imported
from .imported import identifier, number
from .mjcf import read_with

_FREE, _BALL, _SLIDE, _HINGE = 0, 1, 2, 3
_KINDS = {_BALL: "spherical", _SLIDE: "prismatic", _HINGE: "revolute"}
_PRINCIPAL = {(1, 0, 0): "x", (0, 1, 0): "y", (0, 0, 1): "z"}


def _mujoco():
    try:
        import mujoco
    except ImportError:
        raise ModelError("reading and writing MJCF through MuJoCo needs it: pip install 'loopdyn[import]'") from None
    return mujoco


# -- reading ---------------------------------------------------------------------------------

def _strip_assets(mujoco, spec) -> None:
    """Remove what needs files the dynamics does not: mesh (height field, SDF) geoms whose body has
    its inertial given, then meshes and height fields no geom uses, textures and skins."""
    G, FROM = mujoco.mjtGeom, mujoco.mjtInertiaFromGeom
    always = spec.compiler.inertiafromgeom == FROM.mjINERTIAFROMGEOM_TRUE
    for g in list(spec.geoms):
        if g.type in (G.mjGEOM_MESH, G.mjGEOM_HFIELD, G.mjGEOM_SDF):
            body = g.parent
            if not always and (body.explicitinertial or spec.compiler.inertiafromgeom == FROM.mjINERTIAFROMGEOM_FALSE):
                spec.delete(g)                 # else its file gives the body's inertia: kept
    used = {g.meshname for g in spec.geoms} | {g.hfieldname for g in spec.geoms}
    for asset in [*spec.meshes, *spec.hfields]:
        if asset.name not in used:
            spec.delete(asset)
    for material in spec.materials:
        material.textures = [""] * len(material.textures)
    for asset in [*spec.textures, *spec.skins]:
        spec.delete(asset)


def compiled(path):
    """MuJoCo's compiled ``MjModel`` of an MJCF file, without the assets the dynamics does not need."""
    mujoco = _mujoco()
    spec = read_with(mujoco.MjSpec.from_file, path, "MJCF")
    _strip_assets(mujoco, spec)
    return read_with(lambda _: spec.compile(), path, "MJCF")


def _name(mujoco, mj, objtype, i: int, fallback: str) -> str:
    return mujoco.mj_id2name(mj, objtype, i) or fallback


def _axis(a) -> tuple:
    """``(axis, R)``: a principal axis by name with ``R = None``, else 'z' and the rotation taking z onto ``a``."""
    a = np.asarray(a, dtype=float)
    key = tuple(int(c) for c in np.round(a))
    if np.array_equal(a, np.array(key, dtype=float)) and key in _PRINCIPAL:
        return _PRINCIPAL[key], None
    z = np.array([0.0, 0.0, 1.0])
    v, c = np.cross(z, a), float(z @ a)
    if np.linalg.norm(v) < 1e-15:                        # a = -z
        return "z", np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return "z", np.eye(3) + K + K @ K / (1 + c)


class _Reader:
    """One pass over the compiled model's bodies, joints, equalities and actuators."""

    def __init__(self, mujoco, mj, m: Mechanism, fix_base: bool, exclude: set, motors: dict):
        self.mujoco, self.mj, self.m, self.fix_base, self.exclude, self.motors = mujoco, mj, m, fix_base, exclude, motors
        self.frame = {0: BASE}          # body id -> its loopdyn frame (None: left out)
        self.coords = {}                # joint id -> its coordinates' symbols

    def joint_name(self, j: int, b: int) -> str:
        kind = {_FREE: "free", _BALL: "ball", _SLIDE: "slide", _HINGE: "hinge"}[int(self.mj.jnt_type[j])]
        body = _name(self.mujoco, self.mj, self.mujoco.mjtObj.mjOBJ_BODY, b, f"body{b}")
        return _name(self.mujoco, self.mj, self.mujoco.mjtObj.mjOBJ_JOINT, j, f"{body}_{kind}")

    def body(self, b: int) -> None:
        mj, O = self.mj, self.mujoco.mjtObj
        parent = self.frame[int(mj.body_parentid[b])]
        joints = range(mj.body_jntadr[b], mj.body_jntadr[b] + mj.body_jntnum[b])
        if parent is None or any(self.joint_name(j, b) in self.exclude for j in joints):
            self.frame[b] = None                         # left out with its subtree
            return
        name = identifier(_name(self.mujoco, mj, O.mjOBJ_BODY, b, f"body{b}"))
        pending = imported.placement(mj.body_pos[b], imported.quaternion_matrix(*mj.body_quat[b]))
        current = parent
        for j in joints:
            current, pending = self.joint(j, b, current, pending)
        if current == parent or pending.rotations or any(c != 0 for c in pending.p):
            current = self.m.frame(name, current, pending)
        self.frame[b] = current
        R = imported.quaternion_matrix(*mj.body_iquat[b])
        imported.add_body(self.m, name, current, float(mj.body_mass[b]), mj.body_ipos[b],
                          R @ np.diag(mj.body_inertia[b]) @ R.T)

    def joint(self, j: int, b: int, parent: str, pending: Transform) -> tuple:
        """Joint ``j`` of body ``b``: its frame on ``parent`` after ``pending``; returns the frame and
        what comes after it on the way to the body frame."""
        mj, m = self.mj, self.m
        kind, name = int(mj.jnt_type[j]), identifier(self.joint_name(j, b))
        qadr = mj.jnt_qposadr[j]
        if kind == _FREE:
            if parent != BASE or mj.body_jntnum[b] > 1:
                raise ModelError(f"joint {self.joint_name(j, b)!r}: a free joint is imported on a root body, alone")
            self.terms(j, name, ())
            if self.fix_base:                             # held at the origin
                return m.frame(name, BASE), Transform()
            q0 = mj.qpos0[qadr:qadr + 7]
            guess = list(q0[:3]) + imported.zyx_angles(imported.quaternion_matrix(*q0[3:]))
            self.coords[j] = m.joint("free", name, BASE, guess=guess)
            return name, Transform()
        anchor = imported.placement(mj.jnt_pos[j])
        if kind == _BALL:
            q0 = mj.qpos0[qadr:qadr + 4]
            syms = m.joint("spherical", name, parent, placement=pending * anchor,
                           guess=imported.zyx_angles(imported.quaternion_matrix(*q0)))
            self.coords[j] = syms
            self.terms(j, name, syms)
            return name, anchor.inv()
        axis, align = _axis(mj.jnt_axis[j])
        ref = float(mj.qpos0[qadr])
        placement = pending * anchor * (imported.placement((0, 0, 0), align) if align is not None else Transform())
        if ref:                                           # MuJoCo moves by q - ref
            placement = placement * (_rot(axis, -ref) if kind == _HINGE else trans(*_along(axis, -ref)))
        role = "actuator" if j in self.motors.values() else None
        sym = m.joint(_KINDS[kind], name, parent, axis, placement, role=role, guess=ref)
        self.coords[j] = (sym,)
        self.terms(j, name, (sym,))
        after = anchor.inv() if align is None else imported.placement((0, 0, 0), align.T) * anchor.inv()
        return name, after

    def terms(self, j: int, frame: str, syms) -> None:
        """Stiffness, damping and armature of joint ``j`` as loads (refused where loopdyn has no word)."""
        mj, m = self.mj, self.m
        vadr, nv = mj.jnt_dofadr[j], {_FREE: 6, _BALL: 3}.get(int(mj.jnt_type[j]), 1)
        damping, armature = mj.dof_damping[vadr:vadr + nv], mj.dof_armature[vadr:vadr + nv]
        stiffness, friction = float(mj.jnt_stiffness[j]), mj.dof_frictionloss[vadr:vadr + nv]
        what = f"joint {self.joint_name(j, int(mj.jnt_bodyid[j]))!r}"
        if np.any(friction):
            raise ModelError(f"{what}: friction loss {friction.tolist()} is not imported (no Coulomb friction in "
                             "the description)")
        if len(syms) == 1:
            q = syms[0]
            if stiffness:
                m.joint_spring(q, number(stiffness), number(mj.qpos_spring[mj.jnt_qposadr[j]]), name=f"spring_{q}")
            if damping[0]:
                m.joint_damper(q, number(damping[0]), name=f"damper_{q}")
            if armature[0]:
                m.armature(q, number(armature[0]), name=f"armature_{q}")
            return
        if len(syms) == 3 and np.all(damping == damping[0]) and not np.any(armature) and not stiffness:
            if damping[0]:
                m.rotary_damper(frame, number(damping[0]), name=f"damper_{frame}")
            return
        if stiffness or np.any(damping) or np.any(armature):
            raise ModelError(f"{what}: stiffness {stiffness}, damping {damping.tolist()} or armature "
                             f"{armature.tolist()} on a {'free' if len(syms) != 3 else 'ball'} joint is not imported "
                             "(a ball joint's damping, the same on its three speeds, and hinges' and slides' are)")

    def anchor(self, objtype, i: int, pos=None, quat=None):
        """``(frame, placement)`` of a point on a body (``pos``, ``quat`` in the body) or of a site."""
        mj, O = self.mj, self.mujoco.mjtObj
        if objtype == int(O.mjOBJ_SITE):
            b = int(mj.site_bodyid[i])
            return self.frame[b], imported.placement(mj.site_pos[i], imported.quaternion_matrix(*mj.site_quat[i]))
        R = None if quat is None else imported.quaternion_matrix(*quat)
        return self.frame[i], imported.placement(np.zeros(3) if pos is None else pos, R)

    def equality(self, e: int, k: int) -> None:
        mj, E, O = self.mj, self.mujoco.mjtEq, self.mujoco.mjtObj
        if not mj.eq_active0[e]:
            return                                        # off at the start: not a closure of the mechanism
        kind, objtype, data = int(mj.eq_type[e]), int(mj.eq_objtype[e]), mj.eq_data[e]
        o1, o2 = int(mj.eq_obj1id[e]), int(mj.eq_obj2id[e])
        name = _name(self.mujoco, mj, O.mjOBJ_EQUALITY, e, "")
        label = imported.closure_label(self.m, name, k)
        if kind in (int(E.mjEQ_CONNECT), int(E.mjEQ_WELD)):
            site = objtype == int(O.mjOBJ_SITE)
            if kind == int(E.mjEQ_CONNECT):
                a = self.anchor(objtype, o1, None if site else data[0:3])
                b = self.anchor(objtype, o2, None if site else data[3:6])
            else:                                        # body2's pose in body1, as MuJoCo measured it
                a = self.anchor(objtype, o1, None if site else data[3:6], None if site else data[6:10])
                b = self.anchor(objtype, o2)
            if a[0] is not None and b[0] is not None:
                imported.add_closure(self.m, label, a, b, "spherical" if kind == int(E.mjEQ_CONNECT) else "fixed")
        elif kind == int(E.mjEQ_JOINT):
            self.coupling(label, o1, o2, data)
        else:
            raise ModelError(f"equality {name or e!r}: a {E(kind).name[5:].lower()} equality is not imported "
                             "(connect, weld and joint are)")

    def coupling(self, label: str, j1: int, j2: int, data) -> None:
        """``q1 - q1₀ = Σ c_i (q2 - q2₀)^i`` (MuJoCo's joint equality, ``q₀`` the reference)."""
        mj = self.mj
        if j1 not in self.coords or (j2 >= 0 and j2 not in self.coords):
            return
        if len(self.coords[j1]) != 1 or (j2 >= 0 and len(self.coords[j2]) != 1):
            raise ModelError(f"equality {label!r}: a joint equality couples hinges and slides")
        q1, ref1 = self.coords[j1][0], number(mj.qpos0[mj.jnt_qposadr[j1]])
        d = 0 if j2 < 0 else self.coords[j2][0] - number(mj.qpos0[mj.jnt_qposadr[j2]])
        self.m.constraint(q1 - ref1 - sum(number(c) * d**i for i, c in enumerate(data[:5]) if c), name=label)

    def actuator(self, a: int, j: int) -> None:
        mj, O = self.mj, self.mujoco.mjtObj
        name = identifier(_name(self.mujoco, mj, O.mjOBJ_ACTUATOR, a, f"motor{a}"))
        if j in self.coords:
            self.m.actuator(f"tau_{name}", joint=self.coords[j][0])


def _rot(axis: str, angle: float) -> Transform:
    from ..transforms import rot
    return rot(axis, number(angle))


def _along(axis: str, distance: float) -> list:
    return [number(distance) if c == axis else 0 for c in "xyz"]


def _motors(mujoco, mj, actuators: bool) -> dict:
    """Actuator id -> joint id of the motors; anything else refused (unless ``actuators`` is False)."""
    if not actuators:
        return {}
    T, G, B, D = mujoco.mjtTrn, mujoco.mjtGain, mujoco.mjtBias, mujoco.mjtDyn
    out = {}
    for a in range(mj.nu):
        j = int(mj.actuator_trnid[a, 0])
        motor = (int(mj.actuator_trntype[a]) == int(T.mjTRN_JOINT) and int(mj.actuator_gaintype[a]) == int(G.mjGAIN_FIXED)
                 and int(mj.actuator_biastype[a]) == int(B.mjBIAS_NONE) and int(mj.actuator_dyntype[a]) == int(D.mjDYN_NONE)
                 and int(mj.jnt_type[j]) in (_SLIDE, _HINGE))
        if not motor:
            name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or a
            raise ModelError(f"actuator {name!r}: only motors on hinges and slides are imported (a joint "
                             "transmission, fixed gain, no bias or activation); actuators=False leaves them out")
        out[a] = j
    return out


def from_mujoco(path, *, fix_base: bool = False, exclude=(), actuators: bool = True,
                name: str | None = None) -> Mechanism:
    """The :class:`Mechanism` of an MJCF file read and compiled by MuJoCo.

    ``fix_base``: a free root joint is held at the origin (no coordinates).  ``exclude``: names of
    joints whose bodies are left out with their subtrees (and the equalities that reach them).
    ``actuators``: the motors become inputs ``tau_<actuator>`` along their joints (other actuator
    types are refused); False leaves every actuator out.  The coordinates' guesses are MuJoCo's
    ``qpos0`` (where it measured the equalities).
    """
    mujoco = _mujoco()
    mj = compiled(path)
    exclude = set(exclude)
    known = {mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(mj.njnt)}
    if exclude - known:
        raise ModelError(f"joints {sorted(exclude - known)} are not in {str(path)!r} (joints: {', '.join(sorted(known))})")
    m = Mechanism(identifier(name or Path(path).stem))
    m.description = f"imported from MJCF {Path(path).name!r} through MuJoCo {mujoco.__version__}"
    motors = _motors(mujoco, mj, actuators)
    reader = _Reader(mujoco, mj, m, fix_base, exclude, motors)
    for b in range(1, mj.nbody):
        reader.body(b)
    for k, e in enumerate(range(mj.neq)):
        reader.equality(e, k)
    for a, j in motors.items():
        reader.actuator(a, j)
    g = np.asarray(mj.opt.gravity, dtype=float)
    if np.any(g):
        m.gravity([number(c) for c in g])
    return m


# -- writing ---------------------------------------------------------------------------------

def _text(values) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _quaternion(R) -> list:
    """(w, x, y, z) of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    k = int(np.argmax([np.trace(R), R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        w = np.sqrt(1 + np.trace(R)) / 2
        q = [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)]
    else:
        i, j, l = k - 1, k % 3, (k + 1) % 3
        r = np.sqrt(1 + R[i, i] - R[j, j] - R[l, l]) / 2
        v = np.zeros(3)
        v[i], v[j], v[l] = r, (R[j, i] + R[i, j]) / (4 * r), (R[l, i] + R[i, l]) / (4 * r)
        q = [(R[l, j] - R[j, l]) / (4 * r), *v]
    return list(np.asarray(q) * (1 if q[0] >= 0 else -1))


def _rotation(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float) / np.linalg.norm(np.asarray(axis, dtype=float))
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


class _Frames:
    """Each frame as a MuJoCo body: ``parent_T_frame = trans(c + P q) Π rot(a_i, θ_i + g_i·q)`` (constant
    factors between) is a body at ``c`` with a slide along each column of ``P`` and a hinge about each
    turned axis (qpos ``g_i·q``), the frame itself the body turned by the constant rotation ``C``
    left after the hinges.  ``A`` (MuJoCo's dofs × n) maps loopdyn's coordinates to ``qpos``."""

    def __init__(self, mech: Mechanism):
        self.mech, self.q = mech, [c.symbol for c in mech.coordinates]
        self.values = {p.symbol: sp.Float(p.value) for p in mech.parameters}
        self.C = {BASE: np.eye(3)}              # frame -> C
        self.rows, self.joints = [], []         # A's rows; (frame, name, kind, axis) per MuJoCo joint
        self.pos = {}

    def constant(self, expr, what: str) -> np.ndarray:
        e = sp.Matrix(expr).xreplace(self.values)
        if e.free_symbols:
            raise ModelError(f"{what} depends on {', '.join(sorted(map(str, e.free_symbols)))}: save_mjcf writes frames "
                             "whose translation is affine in the coordinates and whose rotations turn about fixed "
                             "axes by affine angles (slides and hinges)")
        return np.array(e.evalf(), dtype=float).reshape(e.shape)

    def add(self, name: str) -> None:
        frame = self.mech.frames[name]
        T, what = frame.transform.subs(self.values), f"frame {name!r}"
        if self.mech.t in T.free_symbols:
            raise ModelError(f"{what}: a transform that moves with time is not written")
        Cp = self.C[frame.parent]
        p0 = self.constant(T.p.xreplace({q: 0 for q in self.q}), f"{what}: translation")
        P = Cp @ self.constant(T.p.jacobian(self.q), f"{what}: translation")
        self.pos[name] = Cp @ p0.ravel()
        for j in np.flatnonzero(np.abs(P).max(axis=0) > 0):
            length = np.linalg.norm(P[:, j])
            self.joint(name, "slide", P[:, j] / length, np.eye(len(self.q))[j] * length)
        C = Cp
        for f in T.rotations:
            if f.matrix is not None:
                C = C @ self.constant(f.matrix, f"{what}: rotation")
                continue
            axis = np.array(f.axis, dtype=float)
            g = self.constant(sp.Matrix([f.angle]).jacobian(self.q), f"{what}: angle").ravel()
            C = C @ _rotation(axis, float(self.constant(sp.Matrix([f.angle.xreplace({q: 0 for q in self.q})]),
                                                        f"{what}: angle")[0, 0]))
            if np.any(g):
                self.joint(name, "hinge", C @ axis, g)
        self.C[name] = C

    def joint(self, frame: str, kind: str, axis, row) -> None:
        """A MuJoCo joint named after its coordinate when its qpos is that coordinate, else after the frame."""
        row = np.asarray(row, dtype=float)
        used = {j[1] for j in self.joints}
        k = np.flatnonzero(row)
        name = str(self.q[k[0]]) if len(k) == 1 and row[k[0]] == 1 else ""
        if not name or name in used:
            name = f"{frame}_{kind}{sum(1 for j in self.joints if j[0] == frame)}"
        self.joints.append((frame, name, kind, axis))
        self.rows.append(row)

    @property
    def A(self) -> np.ndarray:
        return np.array(self.rows).reshape(len(self.rows), len(self.q))


def _merged_inertial(mech, frames: _Frames, name: str):
    """One inertial for the bodies on frame ``name`` (mass, centre, central inertia in the MuJoCo
    body's components), or None."""
    parts = []
    for b in mech.bodies:
        if b.frame == name:
            what = f"body {b.name!r}"
            m = float(frames.constant(sp.Matrix([b.mass]), what)[0, 0])
            c = frames.C[name] @ frames.constant(b.com, what).ravel()
            I = frames.C[name] @ frames.constant(b.inertia, what) @ frames.C[name].T
            parts.append((m, c, I))
    mass = sum(p[0] for p in parts)
    if not parts or mass == 0:
        return None
    c = sum(p[0] * p[1] for p in parts) / mass
    I = sum(p[2] + p[0] * ((p[1] - c) @ (p[1] - c) * np.eye(3) - np.outer(p[1] - c, p[1] - c)) for p in parts)
    return mass, c, I


def _equality_kind(loop) -> str:
    """'connect' for a loop closing a position, 'weld' for one closing the pose; others refused."""
    rotations = {c.replace("a.", "") for c in loop.components if "R" in c}
    if not rotations:
        return "connect"
    relative = {c[3:] for c in loop.components if c.startswith("a.R")}
    pairs = all({f"{i}{j}", f"{j}{i}"} & relative for i, j in ("01", "02", "12"))
    if loop.joint == "fixed" or pairs or len(rotations) == 9:
        return "weld"
    raise ModelError(f"loop {loop.name!r}: MuJoCo's equalities close a position (connect) or a pose (weld); rows "
                     f"{', '.join(loop.components)} close neither and are not written")


def save_mjcf(mechanism: Mechanism, path, q=None) -> Path:
    """Write ``mechanism`` as an MJCF file for MuJoCo's viewer (``python -m mujoco.viewer
    --mjcf=path``); returns the path.

    Each frame is a body (named after it) with a slide per coordinate its translation moves along
    and a hinge per rotation its coordinates turn (a joint's ``qpos`` is that translation or
    angle, a linear combination of loopdyn's coordinates); bodies on a frame are one inertial;
    loops are ``connect`` (position) or ``weld`` (pose) equalities between sites at their frames;
    gravity, and the rotors, dampers, springs and joint inputs on a coordinate that is one joint's
    ``qpos``, are written, other loads and constraints listed in a comment.  The keyframe
    ``guess`` is ``q`` (default: the coordinates' guesses).  Parameters take their values.
    Thin capsules between the frames' origins show the links (no mass, no contacts).
    """
    import xml.etree.ElementTree as ET
    mech, path = mechanism, Path(path)
    if mech.constraints or mech.nonholonomic:
        raise ModelError(f"mechanism {mech.name!r}: constraints other than loops ({', '.join(c.name for c in [*mech.constraints, *mech.nonholonomic])}) "
                         "have no MJCF form here")
    frames = _placed_frames(mech)
    kinds = [_equality_kind(lp) for lp in mech.loops]
    A = frames.A
    root = ET.Element("mujoco", model=mech.name)
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", boundmass="1e-14", boundinertia="1e-14")
    left_out, joint_of = [], _joint_of_coordinate(A, frames.joints)
    gravity = [ld for ld in mech.loads if type(ld).__name__ == "Gravity"]
    ET.SubElement(root, "option", gravity=_text(frames.constant(gravity[0].vector, "gravity").ravel() if gravity
                                                 else np.zeros(3)))
    scale = max([np.linalg.norm(p) for p in frames.pos.values()] + [0.1]) / 60
    elements = {BASE: ET.SubElement(root, "worldbody")}
    attrs = {name: {} for _, name, _, _ in frames.joints}
    _joint_loads(mech, frames, joint_of, attrs, left_out)
    for name, frame in mech.frames.items():
        parent = elements[frame.parent]
        if np.any(frames.pos[name]):
            ET.SubElement(parent, "geom", type="capsule", size=repr(float(scale)), fromto=_text(np.r_[np.zeros(3), frames.pos[name]]),
                          contype="0", conaffinity="0", rgba="0.4 0.6 0.8 1")
        body = elements[name] = ET.SubElement(parent, "body", name=name, pos=_text(frames.pos[name]))
        inertial = _merged_inertial(mech, frames, name)
        if inertial is not None:
            m, c, I = inertial
            ET.SubElement(body, "inertial", pos=_text(c), mass=repr(m),
                          fullinertia=_text([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]))
        for fr, jname, kind, axis in frames.joints:
            if fr == name:
                ET.SubElement(body, "joint", name=jname, type=kind, axis=_text(axis), **attrs[jname])
        ET.SubElement(body, "geom", type="sphere", size=repr(float(2 * scale)), contype="0", conaffinity="0",
                      rgba="0.8 0.5 0.3 1")
    for lp in mech.loops:
        for f in (lp.frame_a, lp.frame_b):
            if elements[f].find(f"site[@name='{f}_site']") is None:
                ET.SubElement(elements[f], "site", name=f"{f}_site", quat=_text(_quaternion(frames.C[f])))
    if mech.loops:
        eq = ET.SubElement(root, "equality")
        for lp, kind in zip(mech.loops, kinds):
            ET.SubElement(eq, kind, name=lp.name, site1=f"{lp.frame_a}_site", site2=f"{lp.frame_b}_site")
    _motors_out(mech, joint_of, root, left_out)
    qv = np.array([c.guess for c in mech.coordinates], dtype=float) if q is None else np.asarray(q, dtype=float)
    if len(A):
        ET.SubElement(ET.SubElement(root, "keyframe"), "key", name="guess", qpos=_text(A @ qv))
    if left_out:
        root.insert(0, ET.Comment(" not written (no one-joint form): " + "; ".join(left_out) + " "))
    ET.indent(root)
    path.write_text(ET.tostring(root, encoding="unicode") + "\n")
    return path


def joint_map(mechanism: Mechanism) -> np.ndarray:
    """``A`` (MuJoCo's dofs × n): the ``qpos`` of the joints :func:`save_mjcf` writes, ``A q``."""
    return _placed_frames(mechanism).A


def _placed_frames(mech: Mechanism) -> "_Frames":
    """Every frame of ``mech`` as the bodies and joints :func:`save_mjcf` writes."""
    frames = _Frames(mech)
    for name in mech.frames:
        frames.add(name)
    return frames


def _joint_of_coordinate(A: np.ndarray, joints) -> dict:
    """Coordinate index -> (joint name, sign) where a joint's qpos is ± that coordinate alone and no
    other joint moves with it."""
    out = {}
    for k in range(A.shape[1]):
        users = np.flatnonzero(A[:, k])
        if len(users) == 1 and np.count_nonzero(A[users[0]]) == 1 and abs(A[users[0], k]) == 1:
            out[k] = (joints[users[0]][1], float(A[users[0], k]))
    return out


def _joint_loads(mech, frames: _Frames, joint_of: dict, attrs: dict, left_out: list) -> None:
    """Rotors, dampers and springs on a coordinate that is one joint's qpos, as that joint's attributes."""
    index = {c.symbol: k for k, c in enumerate(mech.coordinates)}
    keys = {"Armature": ("armature", "inertia_value"), "JointDamper": ("damping", "damping"),
            "JointSpring": ("stiffness", "stiffness")}
    for ld_ in mech.loads:
        kind = type(ld_).__name__
        if kind == "Gravity":
            continue
        k = index.get(getattr(ld_, "variable", None))
        if kind not in keys or k not in joint_of:
            left_out.append(f"{kind} {getattr(ld_, 'name', '')}")
            continue
        jname, sign = joint_of[k]
        attr, field = keys[kind]
        attrs[jname][attr] = repr(float(frames.constant(sp.Matrix([getattr(ld_, field)]), kind)[0, 0]))
        if kind == "JointSpring":
            attrs[jname]["springref"] = repr(sign * float(frames.constant(sp.Matrix([ld_.rest]), kind)[0, 0]))


def _motors_out(mech, joint_of: dict, root, left_out: list) -> None:
    """Inputs along a coordinate that is one joint's qpos as motors (gear ±1: ctrl is the force)."""
    import xml.etree.ElementTree as ET
    index = {c.symbol: k for k, c in enumerate(mech.coordinates)}
    motors = []
    for act in mech.actuators:
        k = index.get(act.variable) if act.kind == "joint" else None
        if k in joint_of:
            motors.append((act.name, *joint_of[k]))
        else:
            left_out.append(f"input {act.name}")
    if motors:
        el = ET.SubElement(root, "actuator")
        for name, joint, sign in motors:
            ET.SubElement(el, "motor", name=name, joint=joint, gear=repr(sign))
