"""Design studies: many runs of the solvers over designs (tables of parameters), in-process
or on Dask."""
from .designs import grid, latin_hypercube
from .optimize import Optimum, optimize
from .sweep import sweep
from .tasks import TASKS, task

__all__ = ["Optimum", "TASKS", "grid", "latin_hypercube", "optimize", "sweep", "task"]
