"""docs/architecture.md's reading order lists every file under src/seahelm/, and only those."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "architecture.md"
BEGIN, END = "<!-- reading-order:begin -->", "<!-- reading-order:end -->"
BULLET = re.compile(r"^- `(src/seahelm/[^`]+)`: \S")


def _listed() -> list[str]:
    text = DOC.read_text(encoding="utf-8")
    assert text.count(BEGIN) == 1 and text.count(END) == 1, "one reading-order section"
    section = text[text.index(BEGIN) + len(BEGIN) : text.index(END)]
    bullets = [line for line in section.splitlines() if line.startswith("- ")]
    malformed = [line for line in bullets if not BULLET.match(line)]
    assert not malformed, f"bullets not of the form - `src/seahelm/PATH`: what it is: {malformed}"
    return [m.group(1) for line in bullets if (m := BULLET.match(line))]


def _files() -> set[str]:
    package = ROOT / "src" / "seahelm"
    return {
        p.relative_to(ROOT).as_posix()
        for p in package.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
    }


def test_every_file_under_src_is_in_the_reading_order() -> None:
    missing = sorted(_files() - set(_listed()))
    assert not missing, f"not in docs/architecture.md's reading order: {missing}"


def test_every_listed_file_exists_and_is_listed_once() -> None:
    listed = _listed()
    assert listed, "the reading order lists no file"
    absent = sorted(set(listed) - _files())
    assert not absent, f"listed in docs/architecture.md's reading order but absent: {absent}"
    twice = sorted({p for p in listed if listed.count(p) > 1})
    assert not twice, f"listed more than once: {twice}"
