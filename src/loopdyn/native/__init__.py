"""Machine code for a compiled model: generated C (``codegen``), the fixed runtime that
partitions, solves and integrates (``runtime.c``), and its build and ctypes binding
(``library``)."""
