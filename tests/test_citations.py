"""Every citation in the repository resolves inside it: the code cites the project's own
``docs/`` (docs/library.md), whose pages and the README link only to files a clone has."""
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: where the code and its prose live (results/ holds generated reports, which cite docs/ too)
CODE = ("reflexlib/", "workflow/", "notebooks/", "benchmarks/", "tests/", "Snakefile", "config.yaml",
        "profiles/", "pyproject.toml")
TEXT = (".py", ".smk", ".ipynb", ".yaml", ".toml", ".md", "Snakefile")
#: the docs/ pages the code cites (docs/model.md, ...), named with or without their folder
DOC = re.compile(r"(?<![\w./-])((?:docs/)?[a-z0-9_]+\.md)\b")
#: a Markdown link's target: [text](target)
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _tracked() -> list[str]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout: the tracked files are not known")
    return [p for p in out.stdout.splitlines() if p.endswith(TEXT)]


def test_the_code_cites_docs_pages_the_repository_has():
    """A page named in the code is ``docs/<page>.md`` and exists; a bare page name would read as
    the specification's, which a clone does not have."""
    bad = []
    for path in (p for p in _tracked() if p.startswith(CODE)):
        for n, line in enumerate((ROOT / path).read_text(errors="replace").splitlines(), 1):
            for page in DOC.findall(line):
                if page in ("README.md", "REPORT.md"):
                    continue
                if not page.startswith("docs/") or not (ROOT / page).is_file():
                    bad.append(f"{path}:{n}: {page}")
    assert not bad, "citations that do not resolve to docs/<page>.md:\n" + "\n".join(bad)


def test_the_docs_and_readme_link_to_files_a_clone_has():
    """Every relative link of README.md and docs/*.md names a file or folder of the checkout
    (results/ too: its committed runs)."""
    bad = []
    pages = ["README.md", *sorted(p for p in _tracked() if p.startswith("docs/") and p.endswith(".md"))]
    for page in pages:
        for target in LINK.findall((ROOT / page).read_text()):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue                                    # a web address or an anchor of the page
            if not ((ROOT / page).parent / target.split("#")[0]).exists():
                bad.append(f"{page}: {target}")
    assert not bad, "links to files the checkout lacks:\n" + "\n".join(bad)
