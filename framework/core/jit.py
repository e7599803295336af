"""Compiled kernels, where a measurement shows they pay: numba, if it is installed.

``jit`` compiles a function with numba (``nopython``, ``fastmath`` off, cached on disk so
that later processes skip the compile); without numba it returns None and callers keep
their numpy route, which stays the reference the tests hold the compiled one against.
Set ``COSSERAT_NO_JIT=1`` to take the numpy route everywhere.

The disk cache lives in one folder per state of the package's sources: numba checks only
the file that defines a cached function, so a kernel inlined from another file (a law, an
element's overload) would otherwise be served stale after that file changed.
``NUMBA_CACHE_DIR``, where set, is left to the user.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

try:  # pragma: no cover - depends on the platform
    import numba
except ImportError:  # pragma: no cover
    numba = None


def _sources_fingerprint() -> str:
    """A digest of the path, size and modification time of every module of the distribution:
    of ``framework`` and of each package installed beside it (the folders next to it with an
    ``__init__.py``), whatever they are called; the framework names none of them."""
    here = Path(__file__).resolve().parents[1]
    root = here.parent
    digest = hashlib.sha1()
    for part in sorted(p for p in root.iterdir() if p.is_dir() and (p / "__init__.py").is_file()):
        for path in sorted(part.rglob("*.py")):
            st = path.stat()
            digest.update(f"{path.relative_to(root)}:{st.st_size}:{st.st_mtime_ns};".encode())
    return digest.hexdigest()[:16]


def _use_versioned_cache() -> None:
    if numba is None or os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "cosserat-strings" / "numba"
    folder = base / _sources_fingerprint()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # pragma: no cover - an unwritable home: numba's default place
        return
    numba.config.CACHE_DIR = str(folder)


_use_versioned_cache()


def cache_is_cold() -> bool:
    """Whether this state of the sources has nothing compiled on disk yet (a first run on this
    machine, or after an update): the kernels it needs will be compiled first, once."""
    if not available():
        return False
    folder = Path(numba.config.CACHE_DIR) if getattr(numba.config, "CACHE_DIR", "") else None
    return folder is not None and not any(folder.rglob("*.nbi"))


def available() -> bool:
    return numba is not None and not os.environ.get("COSSERAT_NO_JIT")


def jit(fn=None, *, inline: bool = False, refcounts: bool = True):
    """``numba.njit(cache=True)`` of ``fn``, or ``fn`` itself when numba is missing (callers check
    :func:`available` before they choose the compiled route).

    ``@jit(inline=True)`` inlines a small function into its callers at numba's level
    (``inline="always"``): a law or one element's kernel called per element. Measured: a
    law called through one more function level cost 60 ns an element, inlined 1 ns.

    ``@jit(refcounts=False)`` compiles ``fn`` without numba's reference counts (it must
    allocate nothing; views are fine): for the loops that run inlined plug-in kernels per
    element. An inlined kernel that takes arrays and returns early leaves counts on those
    arrays in the loop that numba's pruning does not remove, each an atomic call: measured,
    the string element's matrix cost 52 ns with them and 20 ns without.
    """
    if fn is None:
        return lambda f: jit(f, inline=inline, refcounts=refcounts)
    if numba is None:
        return fn
    flags = {} if refcounts else {"_nrt": False}
    return numba.njit(cache=True, nogil=True, inline="always" if inline else "never", **flags)(fn)
