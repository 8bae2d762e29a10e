"""Built-in mechanisms, one module each; every function returns a :class:`~loopdyn.Mechanism`.

Each also ships as a model file in this folder (``<name>.yaml``), written from the function
by ``python -m loopdyn.examples`` and checked against it by the tests.
"""
from importlib import resources
from pathlib import Path

from .bennett import bennett
from .bricard import bricard
from .chain_l import chain_l
from .delta import delta
from .five_bar import five_bar
from .four_bar_pose import four_bar_pose
from .n_four_bar import n_four_bar
from .pendulum import pendulum
from .quick_return import quick_return
from .rpr3 import rpr3
from .rrr3 import rrr3
from .rss_ppap import rss_ppap, rss_ppap_trajectory
from .slider_crank import slider_crank
from .stewart_gough import stewart_gough

CATALOGUE = {
    "bennett": bennett,
    "bricard": bricard,
    "delta": delta,
    "five_bar": five_bar,
    "four_bar_pose": four_bar_pose,
    "n_four_bar": n_four_bar,
    "pendulum": pendulum,
    "quick_return": quick_return,
    "rpr3": rpr3,
    "rrr3": rrr3,
    "rss_ppap": rss_ppap,
    "slider_crank": slider_crank,
    "slider_crank_rigid": lambda: slider_crank(rigid=True),
    "stewart_gough": stewart_gough,
}


def path(name: str) -> Path:
    """The packaged model file of a built-in example."""
    return Path(str(resources.files(__package__) / f"{name}.yaml"))


__all__ = ["CATALOGUE", "bennett", "bricard", "chain_l", "delta", "five_bar", "four_bar_pose", "n_four_bar", "path",
           "pendulum", "quick_return", "rpr3", "rrr3", "rss_ppap", "rss_ppap_trajectory", "slider_crank", "stewart_gough"]
