"""The README's command-line section works as written for a newcomer: the console script by its path in the
virtual environment, example files inside the repository, and the stated exit status of the first example."""

from __future__ import annotations

import re
from pathlib import Path

from experiments.cli import main

REPO = Path(__file__).resolve().parents[3]


def _command_block() -> list[str]:
    text = (REPO / "README.md").read_text()
    section = text[text.index("## Command line"):]
    block = section[section.index("```bash") + 7:section.index("```", section.index("```bash") + 7)]
    return [line for line in block.splitlines() if line.strip()]


def test_examples_call_the_script_in_the_venv_with_files_in_the_repo():
    lines = _command_block()
    assert lines and all(line.startswith(".venv/bin/hinf-lmi ") for line in lines)
    for line in lines:
        for path in re.findall(r"(?:--problem|--config|--compare) ([^\s\]]+)", line):
            if path != "DIR":
                assert (REPO / path).is_file(), path


def test_first_design_example_exits_1_as_the_readme_says(capsys):
    first = next(line for line in _command_block() if " design " in line)
    argv = first.split("#")[0].split()[1:]
    problem = argv[argv.index("--problem") + 1]
    argv[argv.index("--problem") + 1] = str(REPO / problem)
    assert main(argv) == 1
    err = capsys.readouterr().err
    failed = sorted({m for m in re.findall(r"hinf-lmi design: (\w+) \(riccati\)", err)})
    assert failed == ["case12"]
    readme = (REPO / "README.md").read_text()
    assert "exits with status 1, as expected" in readme and "case12" in readme
