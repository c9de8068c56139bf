"""The docs that must not drift: docs/cli.md is the CLI's own help; the
python-api.md example runs."""

from __future__ import annotations

import re
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_cli_reference_is_generated_from_the_help():
    from flightopt.cli.docs import render

    assert (DOCS / "cli.md").read_text() == render(), "docs/cli.md is stale: run `make docs`"


def test_every_command_help_has_an_example():
    from flightopt.cli import cli
    from flightopt.cli.docs import _walk

    import click

    for path, cmd in _walk(cli, ["flightopt"]):
        if isinstance(cmd, click.Group):
            continue
        assert "Example:" in (cmd.help or ""), " ".join(path)


def test_python_api_example_runs(tmp_path, monkeypatch):
    text = (DOCS / "python-api.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks
    code = "\n".join(blocks)
    # the worked example with fewer generations, in a temporary folder
    # (and without the local searches, which plan_flight's and rta's own tests cover: from 20 generations they run
    # for seconds)
    code = (code.replace("windows=5, generations=300)", "windows=5, generations=20, local_search=False)")
            .replace("generations=300", "generations=20")
            .replace("seed=1, generations=500)", "seed=1, generations=20, polish=False)")
            .replace("generations=500", "generations=20"))
    assert "polish=False" in code and "local_search=False" in code
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "python-api.md", "exec"), {"__name__": "__doc_example__"})
