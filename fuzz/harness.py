"""atheris harness: ``python fuzz/harness.py TARGET [libFuzzer options] CORPUS_DIR``.

TARGET is one of grib, scenario, tracks, plan, airspace, flights (fuzz/targets.py). Only
flightopt.errors exceptions may escape a target; any other exception makes
atheris stop and write the crashing input (crash-*)."""

import sys

import atheris

with atheris.instrument_imports(include=["flightopt"]):
    import targets  # noqa: E402  (fuzz/ is on sys.path when run as a script)

if __name__ == "__main__":
    name = sys.argv.pop(1)
    target = targets.TARGETS[name]
    atheris.Setup(sys.argv, target)
    atheris.Fuzz()
