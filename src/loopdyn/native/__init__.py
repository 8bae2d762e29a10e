"""Machine code for a compiled model: generated C (``codegen``), the fixed runtime that
partitions, solves and integrates (``runtime.h``; ``chain.c``, built in double and in long
double; ``runtime.c``), and its build and ctypes binding (``library``)."""
