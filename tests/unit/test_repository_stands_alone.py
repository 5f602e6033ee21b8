"""The repository stands alone: no file in it points at notes or data outside it.

The model notes and published data the project was started from live in ``docs/``
(``docs/model.md``, ``docs/mission.md``, ``docs/references.md``); real data used by
tests and examples is copied in with its provenance.  This test fails when a file
names a path outside the repository or a notes file that is not in it.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: Names of the project's original notes files and of paths outside the repository.
OUTSIDE = re.compile(r"\.\./shared|MODEL\.md|REFERENCE-DATA|ARCHITECTURE\.md|/work/")


def _tracked_text_files():
    out = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    for name in out:
        path = ROOT / name
        if path.suffix in {".nc", ".npz", ".png", ".ulg", ".tlog", ".grib", ".grb"}:
            continue
        try:
            yield name, path.read_text()
        except (UnicodeDecodeError, FileNotFoundError):
            continue


def test_no_file_points_outside_the_repository():
    me = Path(__file__).relative_to(ROOT).as_posix()
    hits = [
        f"{name}:{n}: {line.strip()}"
        for name, text in _tracked_text_files()
        if name != me
        for n, line in enumerate(text.splitlines(), 1)
        if OUTSIDE.search(line)
    ]
    assert not hits, "files point outside the repository:\n" + "\n".join(hits[:20])


#: A page of docs/ as the code and the pages cite it (the page name, ".md" included).
DOC_PATH = re.compile(r"docs/([A-Za-z0-9_\-]+\.md)")
#: A relative markdown link ``[text](target)``: a page, an anchor or both.
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _anchors(markdown: str) -> set[str]:
    """GitHub's anchors of a page's headings: lower case, punctuation dropped, spaces '-'."""
    out = set()
    for line in markdown.splitlines():
        m = re.match(r"^#{1,6} (.*)$", line)
        if m:
            slug = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-")
            out.add(slug)
    return out


def test_every_cited_doc_page_exists():
    missing = sorted(
        f"{name}: docs/{page}"
        for name, text in _tracked_text_files()
        for page in DOC_PATH.findall(text)
        if not (ROOT / "docs" / page).is_file()
    )
    assert not missing, "cited pages that are not in docs/:\n" + "\n".join(missing)


def test_the_docs_relative_links_and_anchors_resolve():
    broken = []
    for page in sorted((ROOT / "docs").rglob("*.md")) + [ROOT / "README.md"]:
        for target in LINK.findall(page.read_text()):
            if re.match(r"[a-z]+:", target):
                continue  # an address, not a file
            file, _, anchor = target.partition("#")
            dest = (page.parent / file).resolve() if file else page
            if not dest.exists():
                broken.append(f"{page.relative_to(ROOT)}: {target} (no such file)")
            elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest.read_text()):
                broken.append(f"{page.relative_to(ROOT)}: {target} (no such heading)")
    assert not broken, "broken links:\n" + "\n".join(broken)


def test_no_source_file_or_doc_page_is_over_600_lines():
    long = [
        f"{name}: {text.count(chr(10))} lines"
        for name, text in _tracked_text_files()
        if (name.startswith("src/") and name.endswith(".py")) or name.endswith(".md")
        if text.count("\n") > 600
    ]
    assert not long, "files over 600 lines:\n" + "\n".join(long)
