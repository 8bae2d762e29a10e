"""MJCF files through Pinocchio's MJCF parser: bodies, joints, inertias and ``equality`` closures.

Pinocchio reads the tree, the inertias, joint damping and armature and the ``connect`` / ``weld``
equalities (point and frame anchors); meshes and textures are not needed.  Joint stiffness is
not kept by that parser (:func:`loopdyn.io.mujoco_model.from_mujoco` keeps it).
"""
from __future__ import annotations

from pathlib import Path

from ..errors import ModelError
from ..mechanism import Mechanism
from .pinocchio_model import from_pinocchio


def _pinocchio():
    try:
        import pinocchio
    except ImportError:
        raise ModelError("importing MJCF and URDF files needs Pinocchio: pip install 'loopdyn[import]'") from None
    return pinocchio


def load_mjcf(path, *, fix_base: bool = False, actuated=(), exclude=()) -> Mechanism:
    """The :class:`Mechanism` of an MJCF file (see :func:`loopdyn.from_pinocchio` for the options)."""
    pin, path = _pinocchio(), Path(path)
    if not path.is_file():
        raise ModelError(f"MJCF file {str(path)!r} does not exist")
    try:
        model, points, frames = pin.buildModelAndConstraintsFromMJCF(str(path))
    except (RuntimeError, ValueError) as exc:
        raise ModelError(f"MJCF file {str(path)!r}: {str(exc).strip().splitlines()[0]}") from None
    return from_pinocchio(model, [*points, *frames], fix_base=fix_base, actuated=actuated,
                          exclude=exclude, name=path.stem)
