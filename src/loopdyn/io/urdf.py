"""URDF files through Pinocchio's URDF parser, with the loop closures a URDF cannot hold.

A URDF is a tree; a closed-loop mechanism is written as the tree of its cut-open chains plus
closures, pairs of frames with the joint they make (``closures=[("rod_end", "rocker_end",
"revolute"), …]``).  The frames are Pinocchio's: links, fixed joints (a common way to mark where
a loop closes: a massless link on a fixed joint) and joints.
"""
from __future__ import annotations

from pathlib import Path

from ..mechanism import Mechanism
from .mjcf import read_with
from .pinocchio_model import _pinocchio, from_pinocchio


def load_urdf(path, closures=(), *, floating: bool = False, actuated=(), exclude=(), guess=None) -> Mechanism:
    """The :class:`Mechanism` of a URDF file and its ``closures`` (see :func:`loopdyn.from_pinocchio`:
    ``(frame_a, frame_b, joint)`` tuples or dicts).  ``floating``: the root link on a free joint
    (named ``root_joint``), else fixed to the base."""
    pin = _pinocchio()
    build = (lambda p: pin.buildModelFromUrdf(p, pin.JointModelFreeFlyer())) if floating else pin.buildModelFromUrdf
    model = read_with(build, path, "URDF")
    return from_pinocchio(model, closures=closures, actuated=actuated, exclude=exclude, guess=guess,
                          name=Path(path).stem)
