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
                  "weather/adm.py", "weather/interp.py", "optimize/dp_labels.py", "optimize/dp_paths.py", "optimize/operators.py")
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


def refresh(root: Path | None = None) -> bool:
    """Delete stale cached kernels (see the module doc); True when it did.
    Once per process for the package; ``root`` (a package folder) for tests."""
    global _done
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
