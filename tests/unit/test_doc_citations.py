"""Documentation cites only what a clone has: no private notes, deviations that exist.

A user's clone has no ``PAPER-NOTES`` or ``VALIDATION.md``; the departures from the paper are
the numbered entries of ``docs/deviations.md``, cited as "deviations N".
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: Names of files that are not in the repository and must not be cited.
MISSING_SOURCES = ("PAPER-NOTES", "VALIDATION.md")


def _documents() -> list[Path]:
    files = [ROOT / "README.md"]
    for folder, patterns in (("docs", ("*.md",)), ("src", ("*.py", "*.md", "*.toml"))):
        for pattern in patterns:
            files += sorted((ROOT / folder).rglob(pattern))
    return files


def test_no_file_cites_notes_a_clone_does_not_have() -> None:
    offences = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for path in _documents()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if any(name in line for name in MISSING_SOURCES)
    ]
    assert offences == []


def test_deviation_citations_name_existing_entries() -> None:
    text = (ROOT / "docs" / "deviations.md").read_text(encoding="utf-8")
    entries = [int(n) for n in re.findall(r"^(\d+)\. \*\*", text, flags=re.MULTILINE)]
    assert entries == list(range(1, len(entries) + 1))
    cited = {
        (path.relative_to(ROOT), int(n))
        for path in _documents()
        for n in re.findall(r"deviations (\d+)", path.read_text(encoding="utf-8"))
    }
    assert sorted((str(p), n) for p, n in cited if n > len(entries)) == []
