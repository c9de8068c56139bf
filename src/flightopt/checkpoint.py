"""Checkpoints of long runs: written atomically (temp file + rename) into the
output folder, so a run killed at any moment leaves the last complete one;
``--resume DIR`` continues from it and ends with the same results as an
uninterrupted run with the same seed.

A checkpoint is one ``.npz`` file: numpy arrays plus a JSON ``meta`` entry
(kind, flightopt version, a fingerprint of the scenario and settings, the
generation to run next, the random generator's state). No pickle: arrays are
loaded with ``allow_pickle=False``.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zipfile

import numpy as np

from flightopt._version import __version__
from flightopt.errors import CheckpointError

NAME = "checkpoint.npz"


def fingerprint(**parts) -> str:
    """A stable hash of the run's inputs (scenario, settings, seed, ...)."""
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def save(directory: str, kind: str, fp: str, arrays: dict, meta: dict) -> str:
    """Write DIR/checkpoint.npz atomically."""
    os.makedirs(directory, exist_ok=True)
    path = os.path.join(directory, NAME)
    full = dict(meta, kind=kind, version=__version__, fingerprint=fp)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".checkpoint-", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, __meta__=np.frombuffer(json.dumps(full).encode(), dtype=np.uint8), **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def load(directory: str, kind: str, fp: str | None = None) -> tuple[dict, dict]:
    """(arrays, meta) of DIR/checkpoint.npz; raises CheckpointError when it is
    missing, unreadable, of another kind or version, or (``fp`` given) of
    another scenario or settings."""
    path = os.path.join(directory, NAME)
    if not os.path.exists(path):
        raise CheckpointError(f"{path}: no checkpoint to resume (the run finished, or never wrote one)")
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:   # our handle: closed on any error
            arrays = {k: z[k] for k in z.files if k != "__meta__"}
            meta = json.loads(bytes(z["__meta__"]).decode())
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:     # truncated, corrupt, foreign
        raise CheckpointError(f"{path}: not a readable flightopt checkpoint ({type(e).__name__}: {e})") from None
    if meta.get("kind") != kind:
        raise CheckpointError(f"{path}: a {meta.get('kind')!r} checkpoint, not {kind!r}")
    if meta.get("version") != __version__:
        raise CheckpointError(f"{path}: written by flightopt {meta.get('version')}, this is {__version__}: "
                              "start the run again")
    if fp is not None and meta.get("fingerprint") != fp:
        raise CheckpointError(f"{path}: from another scenario or other settings (fingerprint "
                              f"{meta.get('fingerprint')} != {fp}); resume with the original options")
    return arrays, meta


def exists(directory: str | None) -> bool:
    """True when DIR holds a checkpoint (readable or not)."""
    return bool(directory) and os.path.exists(os.path.join(directory, NAME))


def remove(directory: str) -> None:
    path = os.path.join(directory, NAME)
    if os.path.exists(path):
        os.unlink(path)


class Journal:
    """Finished runs of an experiment, one JSON line each in DIR/runs.jsonl,
    appended and fsynced as each run ends: rerunning the experiment with the
    same --out reuses them, so a killed experiment loses at most the runs in
    progress. A line cut by a kill is ignored; lines of other settings are
    refused."""

    NAME = "runs.jsonl"

    def __init__(self, directory: str, fp: str):
        os.makedirs(directory, exist_ok=True)
        self.path = os.path.join(directory, self.NAME)
        self.fp = fp
        self.done: dict = {}
        if os.path.exists(self.path):
            with open(self.path, encoding="utf-8") as fh:
                for line in fh:
                    try:
                        rec = json.loads(line)
                    except ValueError:
                        continue                      # cut by a kill
                    if rec.get("fingerprint") != fp:
                        raise CheckpointError(f"{self.path}: runs of another scenario or other settings; "
                                              "use another --out (or delete the file)")
                    self.done[rec["key"]] = rec["result"]

    def get(self, key: str) -> dict | None:
        return self.done.get(key)

    def add(self, key: str, result: dict) -> None:
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps({"fingerprint": self.fp, "key": key, "result": result}, default=float) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        self.done[key] = result
