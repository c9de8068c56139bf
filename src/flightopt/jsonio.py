"""Reading a JSON input file with one-line errors of the caller's type: the
file cannot be read, is not UTF-8, is not JSON, or nests too deeply."""

from __future__ import annotations

import json


def read_json(path, error: type[Exception], what: str = ""):
    """The decoded JSON document of ``path``; ``error`` (a FlightoptError
    subclass) naming the path and the problem otherwise. ``what``: the kind
    of document, for the nesting message ('a plan')."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as e:
        raise error(f"{path}: cannot read ({e.strerror})") from None
    try:
        return json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text (byte {e.start}: {e.reason})") from None
    except json.JSONDecodeError as e:
        raise error(f"{path}: not valid JSON ({e.msg} at line {e.lineno}, column {e.colno})") from None
    except RecursionError:
        raise error(f"{path}: JSON nested too deeply" + (f" to be {what}" if what else "")) from None
