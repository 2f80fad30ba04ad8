"""lt: the parallel-robot laser-tracker lab (see README.md)."""

from lt import jit_cache as _jit_cache

# Before any kernel module is imported: numba picks a kernel's cache folder when the
# kernel is decorated (lt/jit_cache.py).
_jit_cache.install()
