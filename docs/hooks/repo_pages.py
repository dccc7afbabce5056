"""MkDocs hook: the site is built from docs/, but its pages link to the rest of the repository as GitHub shows it.

The README (the site's home page), the studies' pages (studies/README.md, studies/results/) and the speed
artifacts (bench/results/) live outside docs/ on purpose: each sits beside the code that writes it. This hook adds
them to the site under their repository paths and lists the studies' pages in the navigation (their folders are
generated, so a hand-kept list would go stale). A relative link is resolved against the file it is written in, as
GitHub resolves it, then:

- to a file the site holds: rewritten to that page or file, for MkDocs to check as usual;
- to another file of the repository (a spec, a test, a script): kept as its text, since the site has no copy;
- to nothing: left alone, so MkDocs reports it and ``mkdocs build --strict`` fails.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

REPO = Path(__file__).resolve().parents[2]
HOME = "README.md"  # the home page, as index.md
TREES = ("studies/README.md", "studies/results", "bench/results", "CONTRIBUTING.md", "CHANGELOG.md")
LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)")
FENCE = re.compile(r"(?ms)^```.*?^```")
STUDY_ORDER = ("reward", "reward10", "action", "sim2real", "robustness", "gentleness", "anchor")


def _repo_files() -> dict[str, Path]:
    """src_uri -> file for everything the hook adds."""
    out = {"index.md": REPO / HOME}
    for tree in TREES:
        root = REPO / tree
        paths = [root] if root.is_file() else sorted(p for p in root.rglob("*") if p.is_file())
        out.update({p.relative_to(REPO).as_posix(): p for p in paths})
    return out


def on_config(config: Any) -> Any:
    """Append the studies' pages to the navigation: the index, the preregistration, then each study's folder."""
    results = REPO / "studies" / "results"
    studies: list[Any] = [
        {"Overview": "studies/README.md"},
        {"All verdicts": "studies/results/README.md"},
        {"Preregistration": "studies/results/PREREGISTRATION.md"},
    ]
    folders = sorted(p.name for p in results.iterdir() if (p / "README.md").is_file())
    for study in [*STUDY_ORDER, *(f for f in folders if f not in STUDY_ORDER)]:  # a new study's folder: after these
        pages = [f"studies/results/{study}/{name}" for name in ("README.md", "report.md")]
        pages = [p for p in pages if (REPO / p).exists()]
        if pages:
            studies.append({study: pages})
    tables = sorted(p.name for p in results.glob("*.md") if p.name not in ("README.md", "PREREGISTRATION.md"))
    studies.append({"Tables": [f"studies/results/{name}" for name in tables]})
    config["nav"].append({"Studies": studies})
    speed = REPO / "bench" / "results"
    others = sorted(p.relative_to(REPO).as_posix() for p in speed.rglob("*.md") if p.name != "README.md")
    config["nav"].append({"Speed artifacts": ["bench/results/README.md", *others]})
    config["nav"].append({"Contributing": "CONTRIBUTING.md"})
    config["nav"].append({"Changelog": "CHANGELOG.md"})
    return config


def on_files(files: Files, config: Any) -> Files:
    for src_uri, path in _repo_files().items():
        files.append(File.generated(config, src_uri, abs_src_path=str(path)))
    return files


def _site_paths(files: Files) -> dict[str, str]:
    """Absolute file on disk -> its src_uri in the site, for every file the site holds."""
    return {os.path.normpath(f.abs_src_path): f.src_uri for f in files if f.abs_src_path}


def _target(link: str, page_file: File, site: dict[str, str]) -> str | None:
    """The link rewritten into the site, the empty string for a repository file the site lacks, None for nothing."""
    path, _, anchor = link.partition("#")
    real = os.path.normpath(os.path.join(os.path.dirname(page_file.abs_src_path or ""), path))
    if os.path.isdir(real):
        for index in ("README.md", "index.md"):
            if os.path.join(real, index) in site:
                real = os.path.join(real, index)
                break
    if real in site:
        here = os.path.dirname(page_file.src_uri)
        rewritten = os.path.relpath(site[real], here or ".").replace(os.sep, "/")
        return rewritten + (f"#{anchor}" if anchor else "")
    if os.path.exists(real) and Path(real).is_relative_to(REPO):
        return ""
    return None


def on_page_markdown(markdown: str, page: Any, config: Any, files: Files) -> str:
    site = _site_paths(files)

    def fix(match: re.Match[str]) -> str:
        bang, text, link = match.groups()
        if re.match(r"[a-z][a-z0-9+.-]*:", link) or link.startswith("#"):
            return match.group(0)
        target = _target(link, page.file, site)
        if target is None:
            return match.group(0)
        if target == "":
            return f"`{text}`" if text and "`" not in text else text
        return f"{bang}[{text}]({target})"

    pieces, last = [], 0
    for fence in FENCE.finditer(markdown):
        pieces.append(LINK.sub(fix, markdown[last : fence.start()]))
        pieces.append(fence.group(0))
        last = fence.end()
    pieces.append(LINK.sub(fix, markdown[last:]))
    return "".join(pieces)
