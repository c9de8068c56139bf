"""Keep numba's on-disk cache of flightopt's kernels consistent with their sources.

numba invalidates a cached function when the file that defines it changes,
but not when a function it calls or inlines from another module changes: after
an edit to ``simulate/steps.py`` the cached ``simulate._batch`` (which inlines
the engine and its steps) would still run the old code. :func:`refresh`, called
once per process before the first kernel runs (by ``simulate.context``),
hashes the sources of every module that holds kernels and, when the hash
differs from the one recorded beside the cache, deletes the cached kernels so
they are compiled from the current sources. It only touches numba's cache
files in the package's ``__pycache__`` folders (the default cache location;
with ``NUMBA_CACHE_DIR`` set, that folder is the user's to manage) and ignores
a read-only installation.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent
# the modules whose functions are compiled into (or called by) other modules' cached kernels
KERNEL_SOURCES = ("_jit.py", "atmosphere.py", "objective.py", "plan.py", "grid.py", "aircraft", "simulate/__init__.py",
                  "simulate/engine.py", "simulate/cfp.py", "simulate/layout.py", "simulate/segments.py", "simulate/steps.py",
                  "weather/adm.py", "weather/interp.py", "optimize/dp_labels.py", "optimize/dp_paths.py", "optimize/dp_prune.py",
                  "optimize/dp_togo.py", "optimize/operators.py")
MARKER = ROOT / "__pycache__" / "flightopt-kernels.sha256"
_done = False


def sources_hash(root: Path = ROOT) -> str:
    h = hashlib.sha256()
    for entry in KERNEL_SOURCES:
        p = root / entry
        files = sorted(p.rglob("*.py")) if p.is_dir() else ([p] if p.exists() else [])
        for f in files:
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


BLAS_PROBE = "scipy.linalg.cython_blas"


def skip_blas_probe() -> bool:
    """Let numba start without importing scipy.linalg (0.2-0.25 s of every
    command that runs a kernel, on the project's 2-core machine).

    numba's ``numba.np.arraymath``, imported when the first kernel is compiled
    or loaded from the cache, probes for a BLAS by importing
    ``scipy.linalg.cython_blas``; its only use of the answer is whether
    ``np.correlate`` / ``np.convolve`` call ``np.dot`` or a plain loop. No
    flightopt kernel uses them (nor ``np.dot``, whose BLAS numba checks again
    when it types one). The probe's import is made to fail for that one import
    (the module name mapped to None, then removed: a later import of
    scipy.linalg works as usual). True when it was skipped here."""
    import sys

    if "numba.np.arraymath" in sys.modules or BLAS_PROBE in sys.modules:
        return False
    sys.modules[BLAS_PROBE] = None
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        if sys.modules.get(BLAS_PROBE, 0) is None:
            del sys.modules[BLAS_PROBE]
    return True


def load_without_registries() -> bool:
    """Let numba load cached kernels without first loading every lowering
    registry (0.25-0.3 s of every command that runs a kernel, on the project's
    2-core machine), and compile, when it compiles, without its BLAS probe.

    Before it loads a cached function numba refreshes its CPU target context:
    it imports and installs the implementations of every Python and numpy
    construct it can compile (``CPUContext.load_additional_registries``), which
    only compiling reads. Rebuilding a cached function needs the NRT (its
    memory functions' symbols; initialised here) and the code generator, not
    the registries. So the cache's load is made to initialise the NRT only;
    a compilation still refreshes the context first (numba's compiler does,
    ``CompilerBase``), and then :func:`skip_blas_probe` runs just before the
    registries (``numba.np.arraymath`` among them) are imported. Applied once;
    False (and numba left as it is) when this numba's cache has not the
    methods it relies on."""
    from numba.core import caching, cpu
    from numba.core.runtime import rtsys

    cache = caching.Cache
    if getattr(cache.load_overload, "_flightopt", False):
        return False
    if not (hasattr(cache, "_load_overload") and hasattr(cache, "_guard_against_spurious_io_errors")
            and hasattr(cpu.CPUContext, "load_additional_registries")):
        return False
    registries = cpu.CPUContext.load_additional_registries

    def load_overload(self, sig, target_context):
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)

    def load_additional_registries(self):
        skip_blas_probe()
        registries(self)

    load_overload._flightopt = True
    cache.load_overload = load_overload
    cpu.CPUContext.load_additional_registries = load_additional_registries
    return True


def refresh(root: Path | None = None) -> bool:
    """Delete stale cached kernels (see the module doc); True when it did.
    Once per process for the package; ``root`` (a package folder) for tests.
    Also makes numba load kernels without its registries and compile without
    its BLAS probe (:func:`load_without_registries`)."""
    global _done
    if root is None and not _done:
        load_without_registries()
    if root is None:
        if _done or os.environ.get("NUMBA_CACHE_DIR") or os.environ.get("NUMBA_DISABLE_JIT") == "1":
            _done = True
            return False
        _done = True
    root = ROOT if root is None else Path(root)
    marker = root / "__pycache__" / MARKER.name
    want = sources_hash(root)
    try:
        if marker.read_text().strip() == want:
            return False
    except OSError:
        pass
    removed = False
    for f in root.rglob("__pycache__/*.nb[ic]"):
        try:
            f.unlink()
            removed = True
        except OSError:
            pass
    try:
        marker.parent.mkdir(exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=marker.parent, prefix=".kernels-")
        with os.fdopen(fd, "w") as fh:
            fh.write(want + "\n")
        os.replace(tmp, marker)
    except OSError:
        pass                                   # a read-only installation: its cache is the installer's
    return removed
