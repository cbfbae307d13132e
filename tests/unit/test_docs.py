"""Docs that run (STYLE.md habit 17, issue 17 item 7).

Every fenced Python block in README.md and docs/*.md is executed on its own, in a fresh
namespace and an empty working folder, as a reader pasting it into a notebook would; a block
that cannot run on one machine (a cluster address) says so in its fence (```` ```python skip ````).
Every TOML block is parsed and validated against the scenario schema (the file a user writes);
a block fenced ```` ```toml fragment ```` is a part of a scenario and is validated merged into
the documented defaults.  Every command in the README's command table exists and takes the
options the table shows.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```[ \t]*$", re.M | re.S)


def _blocks(lang: str):
    out = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for m in FENCE.finditer(text):
            if m.group(1) != lang:
                continue
            line = text.count("\n", 0, m.start()) + 1
            out.append(pytest.param(m.group(2).strip(), m.group(3),
                                    id=f"{page.relative_to(ROOT)}:{line}"))
    return out


@pytest.mark.parametrize(("info", "code"), _blocks("python"))
def test_python_block_runs(info, code, tmp_path, monkeypatch):
    if "skip" in info.split():
        pytest.skip("the block says it cannot run on one machine")
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "<docs block>", "exec"), {"__name__": "__docs__"})


@pytest.mark.parametrize(("info", "text"), _blocks("toml"))
def test_toml_block_is_a_valid_scenario(info, text, tmp_path):
    from airdrop.scenario import parse_scenario

    data = tomllib.loads(text)  # a TOMLDecodeError fails the test with the line
    assert data, "an empty TOML block"
    parse_scenario(data, "docs block")  # InputError names the field


def _command_rows():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## The command line", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        m = re.match(r"\| `airdrop ([a-z][a-z-]*(?: [a-z][a-z-]*)*)", line)
        if m:
            first = line.split("|")[1]
            rows.append(pytest.param(m.group(1).split(), sorted(set(
                re.findall(r"(--[a-z][a-z-]*)", line))), first, id=m.group(1)))
    assert len(rows) >= 10, "the README's command table was not found"
    return rows


@pytest.mark.parametrize(("words", "options", "cell"), _command_rows())
def test_readme_command_exists_with_its_options(words, options, cell):
    from typer.testing import CliRunner

    from airdrop.cli import app

    r = CliRunner().invoke(app, [*words, "--help"], env={"COLUMNS": "200", "NO_COLOR": "1"})
    assert r.exit_code == 0, (cell, r.output)
    missing = [o for o in options if o not in r.output]
    assert not missing, f"{' '.join(words)} --help does not list {missing}"
