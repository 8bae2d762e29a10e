"""Built-in mechanisms, one module each; every function returns a :class:`~loopdyn.Mechanism`."""
from .rss_ppap import rss_ppap, rss_ppap_trajectory
from .slider_crank import slider_crank

__all__ = ["rss_ppap", "rss_ppap_trajectory", "slider_crank"]
