"""Time integration of a crossing: banded factorisation, compiled kernels, coupled, Hertzian and
reference solvers. Importing it first makes numba's kernel cache match the sources
(`_kernel_cache`)."""

from ._kernel_cache import refresh as _refresh_kernel_cache

_refresh_kernel_cache()
