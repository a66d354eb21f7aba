"""Numba JIT when available, plain Python otherwise (same code, same results, slower).

Shared by every compiled kernel (physics, control), so neither package imports the other
for it. Set ``DRILL_TWIN_NO_JIT=1`` to force the pure-Python path (debugging, coverage).

On-disk caching: Numba keys a function's cache on its own source file only, so a compiled
loop (``loop.run_chunk``) cached before an edit of a kernel it inlines (say
``models/distributed.py``) would keep running the old kernel, silently. The caches therefore live
in a folder named after a fingerprint of every source file of the package (path, size and
modification time, as Numba stamps a single file): any change of the code gives fresh
caches. The folder is ``drill_twin/__pycache__/numba-<fingerprint>`` (or under
``$NUMBA_CACHE_DIR`` if set, or ``~/.cache/drill_twin`` if the package is read-only).
"""

import hashlib
import os
from pathlib import Path

HAVE_NUMBA = False
if os.environ.get("DRILL_TWIN_NO_JIT", "") not in ("1", "true", "yes"):
    try:
        import numba as _numba

        HAVE_NUMBA = True
    except ImportError:  # pragma: no cover - numba is pinned in requirements.txt
        HAVE_NUMBA = False

PACKAGE_DIR = Path(__file__).resolve().parent


def source_fingerprint(root: Path = PACKAGE_DIR) -> str:
    """A digest of the path, size and modification time of every ``.py`` file under
    ``root``: it changes whenever any source file of the package does."""
    digest = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        stat = path.stat()
        digest.update(f"{path.relative_to(root)}:{stat.st_size}:{stat.st_mtime_ns}\n".encode())
    return digest.hexdigest()[:16]


def _writable_dir(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK)


def cache_dir(fingerprint: str) -> Path:
    """Where the compiled kernels of this version of the source are cached."""
    user = os.environ.get("NUMBA_CACHE_DIR")
    candidates = [Path(user) / f"drill_twin-{fingerprint}"] if user else [
        PACKAGE_DIR / "__pycache__" / f"numba-{fingerprint}",
        Path.home() / ".cache" / "drill_twin" / f"numba-{fingerprint}"]
    for path in candidates:
        if _writable_dir(path):
            return path
    return candidates[-1]       # numba reports a cache it cannot write, and still runs


if HAVE_NUMBA:
    _numba.config.CACHE_DIR = str(cache_dir(source_fingerprint()))


KERNELS: list = []      # every function compiled through njit(), for stop_disk_cache()


def njit(fn=None, *, nogil: bool = False, inline: bool = False):
    """Compile ``fn`` in nopython mode with on-disk caching; identity without numba.

    fastmath stays off so that a kernel called from Python and the same kernel inlined in a
    compiled loop give bit-identical results (lockstep vs offline agreement). ``nogil=True``
    (as ``@njit(nogil=True)``) releases the GIL, for loops that run on several threads.
    ``inline=True``: a compiled caller takes in its body at Numba's IR level (no call; a
    call from Python still runs the cached function).
    """
    if fn is None:
        return lambda f: njit(f, nogil=nogil, inline=inline)
    if HAVE_NUMBA:
        kernel = _numba.njit(cache=True, fastmath=False, nogil=nogil,
                             inline="always" if inline else "never")(fn)
        KERNELS.append(kernel)
        return kernel
    return fn


def python_of(kernel):
    """The plain Python function behind a kernel of :func:`njit` (itself without numba):
    for the few calls made from Python on scalars, where loading the compiled code would
    cost more than the call (a first call of any kernel in a process: about 0.9 s of CPU)."""
    return getattr(kernel, "py_func", kernel)


def any_compiled() -> bool:
    """True once any kernel has been compiled or loaded in this process."""
    return any(kernel.signatures for kernel in KERNELS)


def stop_disk_cache() -> None:
    """Compile every kernel of this process afresh instead of loading it from disk: for a
    model or a bit-rock law registered at run time from outside the package, which the
    source fingerprint above cannot see (a cached loop would not know it)."""
    if not HAVE_NUMBA:
        return
    from numba.core.caching import NullCache

    for kernel in KERNELS:
        kernel._cache = NullCache()
