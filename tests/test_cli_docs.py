"""Docs stand alone (issue 12, item 6): no link in README.md or docs/ leaves the repository, the
links of docs/ resolve to files, and docs/semantics.md names only files that exist."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")
OUTSIDE = re.compile(r"(shared/docs/|ddl-semantics\.md|/work/|file://|\.\./\.\./)")


def test_doc_links_stay_in_the_repository() -> None:
    bad = []
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        for m in OUTSIDE.finditer(text):
            bad.append(f"{doc.name}: mentions {m.group(0)!r}")
        for target in LINK.findall(text):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue  # a web address or an anchor
            path = (doc.parent / target.split("#")[0]).resolve()
            if not path.is_relative_to(ROOT):
                bad.append(f"{doc.name}: {target} leaves the repository")
            elif not path.exists() and doc.parent.name == "docs":
                bad.append(f"{doc.name}: {target} does not exist")
    assert not bad, "\n".join(bad)


def test_semantics_page_names_real_files_and_tests() -> None:
    text = (ROOT / "docs" / "semantics.md").read_text(encoding="utf-8")
    for heading in ("## Proof conditions: the factual layer", "## Options", "## Properties",
                    "### Two properties that hold only in part"):
        assert heading in text
    for flag in ("--no-team-defeat", "--ambiguity", "--well-founded"):
        assert flag in text
    paths = set(re.findall(r"`((?:ddlc|tests|lawsets)/[\w/.-]+\.(?:py|lp|ddl))(?:::(\w+))?`", text))
    assert len(paths) >= 8
    for path, test in paths:
        assert (ROOT / path).is_file(), path
        if test:
            assert f"def {test}(" in (ROOT / path).read_text(encoding="utf-8"), (path, test)
    for test in re.findall(r"`(test_\w+)`", text):  # tests named alone live in the agreement tests
        body = (ROOT / "tests" / "test_engines_agree.py").read_text(encoding="utf-8")
        assert f"def {test}(" in body, test
