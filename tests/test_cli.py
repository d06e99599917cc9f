"""The command line's help as a user reads it (issue 29: usage lines that repeated the
program name, an ``export --help`` that named two of its three formats)."""

from __future__ import annotations

import pytest

from inflatables.cli import COMMANDS, main

GROUPS = {"material": ("fit",), "export": ("cad", "moulds", "inp")}
SUBCOMMANDS = [(name, ()) for name in COMMANDS if name not in GROUPS] + [
    (name, (sub,)) for name, subs in GROUPS.items() for sub in subs
]


@pytest.mark.parametrize("name,sub", SUBCOMMANDS, ids=lambda v: v if isinstance(v, str) else "")
def test_every_usage_line_names_the_program_once(name, sub, capsys):
    assert main([name, *sub, "--help"]) == 0
    usage = capsys.readouterr().out.splitlines()[0]
    assert usage.startswith(" ".join(["usage: inflatables", name, *sub])), usage
    assert usage.count("inflatables") == 1, usage


def test_export_help_names_every_format(capsys):
    assert main(["export", "--help"]) == 0
    text = capsys.readouterr().out
    for fmt in ("cad", "moulds", "inp"):
        assert fmt in text, fmt


def test_every_command_is_in_the_cli_docs():
    from pathlib import Path

    docs = (Path(__file__).parents[1] / "docs" / "cli.md").read_text()
    headings = " ".join(line for line in docs.splitlines() if line.startswith("## "))
    for name in COMMANDS:
        assert name in headings.split() or f"{name})" in headings, name
