"""Compiled kernels (numba): each plant's control period and the experts' laws, written once.

A kernel treats each copy on its own in one compiled loop, because at small N the cost of a numpy step is
the per-call overhead of its many small array operations, not the arithmetic; copy ``i`` of a batch of N
gets the same bits as a batch of one. The numpy models in ``uavgym/plants`` are the tests' oracle: tests
compare every kernel with them (to 1e-12; the kernels call the C library's ``tan`` where numpy uses its own
SIMD ``tan``, so the last bit can differ).

Kernels are compiled when numba imports and the environment variable ``UAVGYM_NUMBA`` is not ``0``;
otherwise the same functions run as plain Python (:func:`njit`). numba is imported, and a kernel compiled
(then cached on disk), only when a kernel module is first imported, so ``import uavgym`` stays cheap. A
cached kernel is stamped with every source of ``uavgym`` and ``baselines``, so an edit of any of them (not
only of the kernel's own file) recompiles it.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from pathlib import Path
from types import FunctionType, ModuleType
from typing import Callable

ENV_VAR = "UAVGYM_NUMBA"
"""Set to ``0`` to run the pure-numpy paths everywhere."""


@lru_cache(maxsize=None)
def enabled() -> bool:
    """True when kernels are used: numba is importable and ``UAVGYM_NUMBA`` is not ``0``."""
    if os.environ.get(ENV_VAR, "1").strip() == "0":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


SOURCE_PACKAGES = ("uavgym", "baselines")
"""The packages whose kernels are cached on disk: a cached kernel is valid only for the sources of both as they
were when it was compiled (see :func:`_stamp_caches_with_every_source`)."""


@lru_cache(maxsize=None)
def _sources_stamp() -> tuple:
    """(path, mtime, size) of every Python file of :data:`SOURCE_PACKAGES`, read once per process."""
    root = Path(__file__).resolve().parents[2]
    return tuple((str(f), f.stat().st_mtime_ns, f.stat().st_size)
                 for package in SOURCE_PACKAGES for f in sorted((root / package).rglob("*.py")))


@lru_cache(maxsize=None)
def _stamp_caches_with_every_source() -> None:
    """Make numba's on-disk cache of a uavgym or baselines kernel go stale when any source of the two packages
    changes, not only the kernel's own file.

    numba stamps a cached function with its own file only, but a compiled kernel carries the code of every
    function it calls, from other files too (a plant's equations, ``kernels/scalar.py``, an expert's law): a
    change there would otherwise leave the old machine code running. The stamp here is every source file's
    path, modification time and size; an edit anywhere recompiles the kernels on their next import (once).
    """
    from numba.core.caching import CacheImpl, InTreeCacheLocator, UserWideCacheLocator

    root = str(Path(__file__).resolve().parents[2])
    ours = tuple(os.path.join(root, package) + os.sep for package in SOURCE_PACKAGES)

    class EverySourceStamp:
        def get_source_stamp(self) -> tuple:
            return _sources_stamp()

        @classmethod
        def from_function(cls, py_func, py_file):
            return super().from_function(py_func, py_file) if os.path.abspath(py_file).startswith(ours) else None

    stamped = [type(f"EverySource{base.__name__}", (EverySourceStamp, base), {})
               for base in (InTreeCacheLocator, UserWideCacheLocator)]  # in-tree, else the user-wide cache directory
    CacheImpl._locator_classes[:0] = stamped


def njit(fn: Callable | None = None, *, inline: bool = False) -> Callable:
    """``numba.njit`` with the settings every uavgym kernel uses, or ``fn`` itself when kernels are off.

    IEEE arithmetic (no ``fastmath``: no reassociation, no fused multiply-add), so the compiled function does
    its Python source's arithmetic operation by operation; numpy's error model (a division by zero gives inf
    or nan, as in numpy, instead of raising); ``cache=True`` so a process compiles it once per machine;
    ``nogil=True`` so a caller may run copies on several threads. With kernels off (:func:`enabled`) the
    source runs as plain Python, the same arithmetic, slower; :func:`python_of` gives that source either way.

    ``inline=True`` (as ``@njit(inline=True)``): numba inlines the function into every compiled caller (at its
    IR level; called from Python it runs as any kernel). A compiled call of a function that takes arrays costs
    an atomic reference-count increment and decrement per array argument, more than the arithmetic of a small
    per-copy function; inlined, it costs nothing, and the caller takes longer to compile.
    """
    if fn is None:
        return lambda f: njit(f, inline=inline)
    if not enabled():
        return fn
    import numba

    _stamp_caches_with_every_source()
    return numba.njit(cache=True, nogil=True, fastmath=False, error_model="numpy",
                      inline="always" if inline else "never")(fn)


@lru_cache(maxsize=None)
def per_copy(module: ModuleType) -> ModuleType:
    """The functions of ``module`` (those it defines) compiled for one copy and inlined into their compiled
    callers (:func:`njit` with ``inline=True``), as a module a kernel calls them through: ``plant =
    per_copy(plants.fixed_wing_attitude)``, then ``plant.rates(...)`` inside a kernel. For the elementwise
    functions of the plants' and effects' modules (floats or equal-shaped arrays), which numpy runs on whole
    batches and a kernel per copy: one source for both paths. Each is compiled on its first compiled call
    only. With kernels off, ``module`` itself (the same functions, run by Python)."""
    if not enabled():
        return module
    compiled = ModuleType(f"{module.__name__} (per copy)", module.__doc__)
    for name, value in vars(module).items():
        if isinstance(value, FunctionType) and value.__module__ == module.__name__:
            setattr(compiled, name, njit(value, inline=True))
    return compiled


def _as_libm(function: Callable) -> Callable:
    """``function`` of :mod:`math`, giving NaN where Python raises a domain error and inf where it raises an
    overflow (what the C library gives a compiled kernel, as :data:`libm` says)."""
    def quiet(*args: float) -> float:
        try:
            return function(*args)
        except ValueError:
            return math.nan
        except OverflowError:
            return math.inf
    return quiet


def _libm() -> ModuleType:
    if enabled():
        return math
    quiet = ModuleType("math (as the C library)", "math's functions, NaN or inf where Python's raise")
    for name, value in vars(math).items():
        if not name.startswith("_"):
            setattr(quiet, name, _as_libm(value) if callable(value) else value)
    return quiet


libm = _libm()
"""The math module a kernel calls (``libm.sin(x)``): :mod:`math` itself when kernels are compiled (numba calls
the C library, which gives NaN for sin(inf) or sqrt(-1) and inf for exp(1000)); with kernels off, math's
functions giving NaN where Python raises a domain error and inf where it raises an overflow, so a kernel run as
Python lets a diverging copy end its episode as the compiled one does instead of raising (except log(0) and
atanh(+-1), NaN here and -inf / +-inf in C: on a copy that has diverged already)."""


def python_of(kernel: Callable) -> Callable:
    """The Python source of a kernel made by :func:`njit` (what runs with kernels off)."""
    return getattr(kernel, "py_func", kernel)


MIN_ROWS_PER_THREAD = 1024
"""Copies per thread below which splitting a kernel call over threads costs more than it saves."""

_pools: dict[int, ThreadPoolExecutor] = {}


def for_row_chunks(call: Callable[[slice], None], num_rows: int, threads: int) -> None:
    """Run ``call(rows)`` over contiguous chunks of ``range(num_rows)``, on up to ``threads`` threads.

    For kernels compiled with ``nogil``: each chunk's copies are computed exactly as in one call (the
    copies are independent), so the result does not depend on ``threads``. The calling thread runs the
    first chunk; fewer than :data:`MIN_ROWS_PER_THREAD` copies per thread are not split.
    """
    chunks = max(1, min(int(threads), num_rows // MIN_ROWS_PER_THREAD))
    if chunks == 1:
        call(slice(0, num_rows))
        return
    pool = _pools.get(chunks - 1)
    if pool is None:
        pool = _pools[chunks - 1] = ThreadPoolExecutor(chunks - 1, thread_name_prefix="uavgym-kernel")
    bounds = [num_rows * k // chunks for k in range(chunks + 1)]
    futures = [pool.submit(call, slice(bounds[k], bounds[k + 1])) for k in range(1, chunks)]
    call(slice(bounds[0], bounds[1]))
    for future in futures:
        future.result()
