"""The documentation's links: every relative link of a Markdown file and every docs/*.md a text
names lead to a file of the repository, and every #anchor to one of its headings."""
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MARKDOWN = sorted([*REPO.glob("*.md"), *REPO.glob("docs/*.md"), *REPO.glob("config/*.md")])
LINK = re.compile(r"\]\(([^)\s]+)\)")
NAMED_DOC = re.compile(r"\bdocs/[\w-]+\.md\b")


def anchors(path: Path) -> set[str]:
    """GitHub's anchors of a Markdown file's headings: lower case, punctuation dropped, spaces to -."""
    headings = re.findall(r"^#+\s+(.+?)\s*$", path.read_text(), re.M)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in headings}


def test_anchors_follow_githubs_rule():
    assert re.sub(r"[^\w\- ]", "", "Cold starts from the neighbours".lower()).replace(" ", "-") == \
        "cold-starts-from-the-neighbours"


@pytest.mark.parametrize("document", MARKDOWN, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_leads_to_a_file_and_heading(document):
    broken = []
    for target in LINK.findall(document.read_text()):
        if re.match(r"[a-z]+:", target):  # https:, mailto:
            continue
        name, _, anchor = target.partition("#")
        path = (document.parent / name).resolve() if name else document
        if not path.exists():
            broken.append(f"{target}: no file {path}")
        elif anchor and path.suffix == ".md" and anchor not in anchors(path):
            broken.append(f"{target}: no heading #{anchor} in {path.name}")
    assert not broken, f"{document.name}: {broken}"


def test_every_docs_page_a_text_names_exists():
    texts = [*MARKDOWN, *REPO.glob("workflow/**/*.py"), *REPO.glob("workflow/**/*.smk"),
             *REPO.glob("workflow/schemas/*.yaml"), *REPO.glob("config/*.yaml"), *REPO.glob("scripts/*.py")]
    missing = {(str(t.relative_to(REPO)), name) for t in texts for name in NAMED_DOC.findall(t.read_text())
               if not (REPO / name).is_file()}
    assert not missing
