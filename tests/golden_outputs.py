"""Golden outputs of whole commands: what the restructure (and any refactor)
must leave byte-identical. ``python tests/golden_outputs.py capture DIR``
runs the commands into DIR and writes tests/golden/manifest.json;
``python tests/golden_outputs.py digest DIR`` runs them and prints the
digests as JSON (the test, tests/test_golden.py, runs that twice in a child
process with an empty numba cache: the first run compiles every kernel, the
second loads them from the cache, and both must equal the manifest)."""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

GOLDEN = Path(__file__).resolve().parent / "golden" / "manifest.json"
from flightopt.killtest import strip_timing as _strip  # noqa: E402  (JSON without its wall-clock keys)

# (name, CLI arguments with {out} for the output folder and {tmp} for the run's scratch folder). The images and
# pages are not pinned (BINARY), so only the demo draws them (the same data files either way:
# tests/test_parallel_plots.py); the others run with --no-plots
COMMANDS = [
    ("demo", ["demo", "--out", "{out}"]),
    ("plan_ort", ["plan", "ort", "--scenario", "demo", "--alt-ft", "35000", "--mach", "0.84",
                  "--out", "{tmp}/ort.json"]),
    ("simulate", ["simulate", "--scenario", "demo", "--plan", "{tmp}/ort.json", "--no-plots", "--out", "{out}"]),
    ("dp", ["dp", "--scenario", "demo", "--plan", "{tmp}/ort.json", "--no-plots", "--out", "{out}"]),
    ("hybrid", ["optimize", "--scenario", "demo", "--generations", "60", "--hybrid", "--seed", "3", "--no-plots",
                "--out", "{out}"]),
    ("rta_small", ["rta", "--scenario", "demo", "--windows", "5", "--generations", "40", "--seed", "2",
                   "--no-plots", "--out", "{out}"]),
    ("reference", ["reference", "--track", "src/flightopt/data/fr24_wk24_lszh_mmun_20240406.json",
                   "--aircraft", "A343", "--scenario", "wk24", "--generations", "15", "--no-plots", "--out", "{out}"]),
]
BINARY = (".png", ".html")          # images and the report embed fonts/metadata: not pinned


def digest(folder: Path) -> dict:
    """{relative path: sha256} of every output file (JSON without its timing keys; images left out)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if not p.is_file() or p.suffix in BINARY or p.name.startswith("checkpoint"):
            continue
        data = p.read_bytes()
        if p.suffix == ".json" and p.name != "run.json":
            data = json.dumps(_strip(json.loads(data)), sort_keys=True).encode()
        if p.name == "run.json":            # holds the output folder's own path
            d = json.loads(data)
            d.pop("out_dir", None)
            data = json.dumps(d, sort_keys=True).encode()
        out[str(p.relative_to(folder))] = hashlib.sha256(data).hexdigest()
    return out


def run_all(base: Path) -> dict:
    from click.testing import CliRunner

    from flightopt.cli import cli

    tmp = base / "_tmp"
    tmp.mkdir(parents=True, exist_ok=True)
    result = {}
    for name, args in COMMANDS:
        out = base / name
        argv = [a.format(out=out, tmp=tmp) for a in args]
        r = CliRunner().invoke(cli, argv)
        if r.exit_code != 0:
            raise RuntimeError(f"{name}: exit {r.exit_code}: {r.output}")
        result[name] = digest(out) if out.exists() else {}
    return result


FIRST_RUN = Path(__file__).resolve().parent / ".golden-first-run.json"


def first_run(base: Path) -> dict:
    """``make test``'s build step: the golden commands run in this process
    against the package's own numba cache, then the rest of
    :mod:`flightopt._warm`, so the test workers load every kernel. When the
    cache was empty (a fresh clone, or sources changed since it was filled),
    the kernels were compiled by this very run: its digests are then the
    golden test's "compiled" run (written to FIRST_RUN with the sources'
    hash), and the test only has to add the "cached" run."""
    from flightopt import _kernel_cache, _warm

    _kernel_cache.refresh()
    compiled = not any(_kernel_cache.ROOT.rglob("__pycache__/*.nbi"))
    res = run_all(base)
    _warm.main()
    out = {"sources": _kernel_cache.sources_hash(), "compiled": compiled, "digests": res}
    FIRST_RUN.write_text(json.dumps(out, sort_keys=True) + "\n")
    return out


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "first-run":
        r = first_run(Path(sys.argv[2]))
        print(f"golden commands run ({'kernels compiled' if r['compiled'] else 'kernels loaded from the cache'}), "
              f"kernels warm: {FIRST_RUN.name}")
        sys.exit(0)
    if len(sys.argv) != 3 or sys.argv[1] not in ("capture", "digest"):
        sys.exit("usage: python tests/golden_outputs.py capture|digest|first-run DIR")
    res = run_all(Path(sys.argv[2]))
    if sys.argv[1] == "digest":
        print(json.dumps(res))
        sys.exit(0)
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(json.dumps(res, indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN}: {sum(len(v) for v in res.values())} files")
