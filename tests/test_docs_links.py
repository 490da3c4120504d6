"""The documentation stands on its own in a user's clone.

Every relative link in README.md, CHANGELOG.md and docs/**/*.md names a file (and, with a
``#fragment``, a heading) that exists inside the repository, and no project file points to
the team's internal design note, which a clone does not have.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = ("../shared", "DESIGN.md")

FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.S | re.M)
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1", re.S)
INLINE_LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s.*)?$", re.M)
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")
HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$", re.M)


def doc_files(root: Path = ROOT) -> list[Path]:
    return [root / "README.md", root / "CHANGELOG.md", *sorted((root / "docs").rglob("*.md"))]


def prose(text: str) -> str:
    """The text without fenced code blocks and code spans (links there are not links)."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]|\[([^\]]*)\]\([^)]*\)", r"\1", heading).strip().lower()
    return re.sub(r"\s", "-", re.sub(r"[^\w\- ]", "", text))


def anchors(path: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for heading in HEADING.findall(FENCE.sub("", path.read_text(encoding="utf-8"))):
        base = slug(heading)
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def broken_links(path: Path, root: Path = ROOT) -> list[str]:
    """Each relative link of ``path`` that does not resolve, as 'target: why'."""
    if not path.exists():
        return [f"{path.name}: the file itself is missing"]
    text = prose(path.read_text(encoding="utf-8"))
    problems = []
    for target in INLINE_LINK.findall(text) + REFERENCE_DEF.findall(text):
        if SCHEME.match(target):
            continue  # http(s), mailto: outside the repository by intent
        name, _, fragment = target.partition("#")
        resolved = (path.parent / name).resolve() if name else path
        if root.resolve() not in (resolved, *resolved.parents):
            problems.append(f"{target}: outside the repository")
        elif not resolved.exists():
            problems.append(f"{target}: no such file")
        elif fragment and resolved.suffix == ".md" and fragment not in anchors(resolved):
            problems.append(f"{target}: no heading #{fragment} in {resolved.relative_to(root.resolve())}")
    return problems


def project_files(root: Path = ROOT) -> list[Path]:
    """Docs, code, configuration and tests a clone ships (this file names the strings)."""
    here = Path(__file__).resolve()
    files = set(doc_files(root))
    for pattern in ("*.md", "*.py", "*.yaml", "*.yml", "*.xml", "*.cfg", "*.txt", "*.sh", "*.cff"):
        for sub in ("src", "tests", "scripts", "docs", ".ci"):
            files.update((root / sub).rglob(pattern))
        files.update(root.glob(pattern))
    return sorted(f for f in files if f.is_file() and f.resolve() != here
                  and "egg-info" not in f.parts[-2] and "__pycache__" not in f.parts)


def test_the_doc_files_exist():
    missing = [str(p.relative_to(ROOT)) for p in doc_files() if not p.exists()]
    assert missing == []


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves_inside_the_repository(path):
    assert broken_links(path) == []


def test_no_project_file_points_to_the_internal_design_note():
    hits = [f"{p.relative_to(ROOT)}:{n}: {line.strip()}"
            for p in project_files()
            for n, line in enumerate(p.read_text(encoding="utf-8", errors="replace").splitlines(), 1)
            if any(word in line for word in FORBIDDEN)]
    assert hits == []


def test_the_link_check_can_fail(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "a.md").write_text("# A\n\n## Two words\n")
    page = tmp_path / "README.md"
    page.write_text(
        "[ok](docs/a.md) [ok](docs/a.md#two-words) [web](https://example.org) [here](#top)\n"
        "# Top\n"
        "[gone](docs/missing.md) [bad anchor](docs/a.md#nowhere) [out](../elsewhere.md)\n"
        "`[in code](docs/missing.md)`\n"
        "```\n[in a fence](docs/missing.md)\n```\n"
        "![figure](docs/missing.png)\n[ref]: docs/gone.md\n")
    assert broken_links(page, root=tmp_path) == [
        "docs/missing.md: no such file",
        "docs/a.md#nowhere: no heading #nowhere in docs/a.md",
        "../elsewhere.md: outside the repository",
        "docs/missing.png: no such file",
        "docs/gone.md: no such file",
    ]
