"""The readable reference path: the simulator's own Python source run
interpreted, in a child process with ``NUMBA_DISABLE_JIT=1`` (every
``njit`` function, the backends' physics and the weather lookups included,
is then plain Python). The compiled path is tested equal to it.

``python -m flightopt.simulate.reference IN.npz OUT.npz`` is the child's
entry point: IN holds the kernel arguments (see :func:`run`), OUT the result
rows and the seconds per plan."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from typing import TYPE_CHECKING

import numpy as np

from flightopt.grid import GridArrays

if TYPE_CHECKING:
    from flightopt.simulate.context import SimContext


def _flatten(args: tuple) -> tuple[dict, list]:
    """Kernel arguments (arrays, numbers, tuples of them) -> (npz arrays, spec)."""
    arrays, spec = {}, []
    for i, a in enumerate(args):
        if isinstance(a, tuple):
            spec.append(["tuple", len(a), [np.ndim(x) == 0 for x in a], type(a).__name__])
            for j, x in enumerate(a):
                arrays[f"a{i}_{j}"] = np.asarray(x)
        else:
            spec.append(["one", np.ndim(a) == 0])
            arrays[f"a{i}"] = np.asarray(a)
    return arrays, spec


def _unflatten(z, spec: list) -> list:
    out = []
    for i, s in enumerate(spec):
        if s[0] == "tuple":
            items = tuple(z[f"a{i}_{j}"].item() if scalar else z[f"a{i}_{j}"] for j, scalar in zip(range(s[1]), s[2]))
            out.append(GridArrays(*items) if s[3] == "GridArrays" else items)
        else:
            out.append(z[f"a{i}"].item() if s[1] else z[f"a{i}"])
    return out


def run(lat: np.ndarray, vert: np.ndarray, ctx: SimContext) -> tuple[np.ndarray, float]:
    """Simulate plans (compact encoding) with the interpreted engine: (raw
    result rows, seconds per plan measured in the child)."""
    args = (int(ctx.aircraft.backend_id), ctx.aircraft.params, ctx.w4, ctx.adm_args, ctx.grid_args,
            np.ascontiguousarray(lat, dtype=np.int64), np.array(vert, dtype=np.int64), ctx.cf, ctx.ic, ctx.cn)
    arrays, spec = _flatten(args)
    with tempfile.TemporaryDirectory(prefix="flightopt-ref-") as d:
        inp, out = os.path.join(d, "in.npz"), os.path.join(d, "out.npz")
        np.savez(inp, spec=np.array(json.dumps(spec)), **arrays)
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        proc = subprocess.run([sys.executable, "-m", "flightopt.simulate.reference", inp, out], env=env,
                              capture_output=True, text=True)
        if proc.returncode != 0:
            from flightopt.errors import SimulationError

            last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            raise SimulationError(f"reference simulation failed: {last}")
        with np.load(out) as z:
            return z["raw"], float(z["s_per_plan"])


def _main(inp: str, out: str) -> None:
    from flightopt.simulate import cfp as CF
    from flightopt.simulate import layout as L

    with np.load(inp) as z:
        b, P, w4, adm, grid, lat, vert, cf, ic, cn = _unflatten(z, json.loads(str(z["spec"])))
    raw = np.zeros((lat.shape[0], L.N_RESULT))
    res = np.zeros(L.N_RESULT)
    buf = np.zeros((1, L.N_COLS))
    t = time.perf_counter()
    for k in range(lat.shape[0]):
        CF.fly(b, P, w4, adm, grid, lat[k], vert[k].copy(), cf, ic, cn, res, buf, buf, False,
               np.zeros(ic[L.IC_NCHANGE] + 2, dtype=np.int64), -1, np.empty((0, 4)), np.empty((0, 4)))
        raw[k] = res
    np.savez(out, raw=raw, s_per_plan=(time.perf_counter() - t) / max(lat.shape[0], 1))


if __name__ == "__main__":
    _main(sys.argv[1], sys.argv[2])
