"""The reference problems shipped in ``tests/data`` are the project's shared set, unchanged."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
SHARED = Path(__file__).resolve().parents[2] / "shared" / "reference" / "problems.json"


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_reference_copy_matches_its_checksum_and_the_shared_set():
    recorded = (DATA / "reference_problems.json.sha256").read_text().split()[0]
    copy = _sha256(DATA / "reference_problems.json")
    assert copy == recorded
    if SHARED.is_file():  # beside a checkout of the project: the copy must still be the shared set
        assert copy == _sha256(SHARED)


def test_reference_set_has_the_paper_problem():
    problems = json.loads((DATA / "reference_problems.json").read_text())
    assert "paper" in {p["name"] for p in problems}
    assert len(problems) == 25
