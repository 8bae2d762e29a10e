"""MJCF files through Pinocchio's MJCF parser: bodies, joints, inertias and ``equality`` closures.

Pinocchio reads the tree, the inertias, joint damping and armature and the ``connect`` / ``weld``
equalities (point and frame anchors); meshes and textures are not needed.  Joint stiffness, a
ball joint's damping and the actuators are not kept by that parser
(:func:`loopdyn.io.mujoco_model.from_mujoco`, through MuJoCo's own parser, keeps them).
"""
from __future__ import annotations

from pathlib import Path

from ..errors import ModelError
from ..mechanism import Mechanism
from .pinocchio_model import _pinocchio, from_pinocchio


def read_with(parser, path, kind: str):
    """``parser(str(path))``, its failures (a missing file, XML that does not parse, an element it
    refuses) as one-line :class:`ModelError` naming the file."""
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{kind} file {str(path)!r} does not exist")
    try:
        return parser(str(path))
    except Exception as exc:  # noqa: BLE001 - the parsers raise RuntimeError, ValueError, their own types
        lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
        raise ModelError(f"{kind} file {str(path)!r}: {lines[0] if lines else type(exc).__name__}") from None


def load_mjcf(path, *, fix_base: bool = False, actuated=(), exclude=(), closures=(), guess=None) -> Mechanism:
    """The :class:`Mechanism` of an MJCF file read by Pinocchio (the options as
    :func:`loopdyn.from_pinocchio` has them)."""
    pin = _pinocchio()
    model, points, frames = read_with(pin.buildModelAndConstraintsFromMJCF, path, "MJCF")
    return from_pinocchio(model, [*points, *frames], closures=closures, fix_base=fix_base, actuated=actuated,
                          exclude=exclude, guess=guess, name=Path(path).stem)
