"""Render docs/cli.md from the CLI's own --help texts, so the reference cannot
drift from the code: ``python -m flightopt.cli.docs > docs/cli.md`` (``make
docs``); a test checks the file is up to date."""

from __future__ import annotations

import click

from flightopt.cli import cli

HEADER = """# Command reference

Generated from `flightopt --help` by `make docs` (`python -m flightopt.cli.docs > docs/cli.md`);
`tests/test_docs.py` fails when this file and the code disagree. Errors from bad input print
one line `error: ...` on stderr and exit with code 2.
"""


def _walk(cmd: click.Command, path: list[str]):
    yield path, cmd
    if isinstance(cmd, click.Group):
        for name in sorted(cmd.list_commands(None)):
            yield from _walk(cmd.get_command(None, name), path + [name])


def render() -> str:
    out = [HEADER]
    for path, cmd in _walk(cli, ["flightopt"]):
        ctx = click.Context(cmd, info_name=" ".join(path), terminal_width=100, max_content_width=100,
                            help_option_names=["-h", "--help"])
        text = cmd.get_help(ctx)
        out.append(f"\n## `{' '.join(path)}`\n\n```\n{text}\n```\n")
    return "".join(out)


if __name__ == "__main__":
    print(render(), end="")
