"""Design studies: many runs of the solvers over designs (tables of parameters), in-process
or on Dask."""
from .designs import grid, latin_hypercube
from .sweep import sweep
from .tasks import TASKS, task

__all__ = ["TASKS", "grid", "latin_hypercube", "sweep", "task"]
