"""The repository stands on its own: no file points outside it, and what the code and docs
cite in docs/model.md (sections, anchors, test names, files) exists."""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODEL_DOC = ROOT / "docs" / "model.md"
CHECKED = ("README.md", "docs", "drill_twin", "test", "benchmarks", "config")
# written in pieces so that this file does not match itself
OUTSIDE = [s.encode() for s in ("../" + "shared", "/work/" + "shared", "MODEL" + "_NOTES")]


def _files(*paths: str) -> list[Path]:
    """The repository's files (tracked, or new and not ignored) under ``paths``."""
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard",
                          *paths], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.split()
    return [ROOT / f for f in out if (ROOT / f).is_file()]


def _slug(heading: str) -> str:
    """The anchor a Markdown heading gets (GitHub's rule)."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _headings() -> dict[str, str]:
    text = MODEL_DOC.read_text()
    return {h: _slug(h) for h in re.findall(r"^#{2,3} (.+)$", text, flags=re.M)}


def test_no_file_cites_anything_outside_the_repository():
    hits = []
    for path in _files(*CHECKED):
        for number, line in enumerate(path.read_bytes().splitlines(), 1):
            if any(needle in line for needle in OUTSIDE):
                hits.append(f"{path.relative_to(ROOT)}:{number}")
    assert not hits, f"files citing something outside the repository: {hits}"


def test_cited_model_doc_sections_exist():
    """Citations of a section by name (the doc's path, a comma, the heading, then a closing
    parenthesis, bracket or semicolon) and links to an anchor, in code and docs."""
    headings = _headings()
    missing = []
    for path in _files(*CHECKED):
        if path.suffix not in (".py", ".md", ".yaml") or path == Path(__file__):
            continue
        text = path.read_text()
        for cited in re.findall(r"docs/model\.md, ([^)\];]+)[)\];]", text):
            if " ".join(cited.split()) not in headings:
                missing.append(f"{path.relative_to(ROOT)}: section {cited!r}")
        for anchor in re.findall(r"model\.md#([\w-]+)", text):
            if anchor not in headings.values():
                missing.append(f"{path.relative_to(ROOT)}: anchor #{anchor}")
    assert not missing, missing
    assert len(headings) >= 10


def test_model_doc_names_only_tests_that_exist():
    cited = set(re.findall(r"(?<![/\w])(test_\w+)\b(?!\.py)", MODEL_DOC.read_text()))
    defined = set()
    for path in _files("test"):
        if path.suffix == ".py":
            defined |= set(re.findall(r"^def (test_\w+)", path.read_text(), flags=re.M))
    assert len(cited) > 20
    assert not sorted(cited - defined), sorted(cited - defined)


def test_model_doc_links_resolve():
    text = MODEL_DOC.read_text()
    links = [link for link in re.findall(r"\]\(([^)\s#]+)(?:#[^)\s]*)?\)", text)
             if "://" not in link]
    assert links and all((MODEL_DOC.parent / link).exists() for link in links), links
