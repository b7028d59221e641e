"""Hooks of the docs site (mkdocs.yml).

The pages link to the repository's own files (``../conf/...``, ``../../results/...``,
``../src/...``), which the site does not hold. Each such link is checked against the
checkout, so that a link to a file that is gone fails the strict build as a broken page link
does; then it points at the file in the repository where mkdocs.yml names one
(``repo_url``), and is otherwise written as the file's path.

The tutorials (docs/tutorials/*.py) are rendered to HTML by mkdocs-jupyter, past mkdocs's
own link checks: their links to other pages (``../reproducibility.md``, right for a reader
of the file) are checked here and pointed at those pages in the site."""

from __future__ import annotations

import logging
import posixpath
import re
from pathlib import Path

log = logging.getLogger("mkdocs.plugins.embedrl")
LINK = re.compile(r"\[([^\]]*)\]\(([^)\s#]+)(#[^)\s]*)?\)")
HREF = re.compile(r'href="([^":#]+\.(?:md|py))(#[^"]*)?"')


def on_page_markdown(markdown: str, page, config, files) -> str:
    docs = Path(config["docs_dir"]).resolve()
    root = docs.parent
    base = (docs / page.file.src_uri).parent
    repo = (config.get("repo_url") or "").rstrip("/")

    def outside(match: re.Match) -> str:
        target = match.group(2)
        if "://" in target or target.startswith(("mailto:", "/")):
            return match.group(0)
        path = (base / target).resolve()
        if path.is_relative_to(docs):
            return match.group(0)                  # the site's own: mkdocs checks it
        if not path.is_relative_to(root) or not path.exists():
            log.warning("%s links to %s, which is not in the repository", page.file.src_uri,
                        target)
            return match.group(0)
        where = path.relative_to(root).as_posix()
        if repo:
            return f"[{match.group(1)}]({repo}/blob/main/{where}{match.group(3) or ''})"
        return f"{match.group(1)} (`{where}` in the repository)"

    return LINK.sub(outside, markdown)


def on_page_content(html: str, page, config, files) -> str:
    if not page.file.src_uri.startswith("tutorials/"):
        return html
    base = posixpath.dirname(page.file.src_uri)

    def to_page(match: re.Match) -> str:
        uri = posixpath.normpath(posixpath.join(base, match.group(1)))   # tutorials/../x.md
        linked = None if uri.startswith("..") else files.get_file_from_path(uri)
        if linked is None or linked.page is None:
            log.warning("%s links to %s, which is not a page of the site", page.file.src_uri,
                        match.group(1))
            return match.group(0)
        return f'href="{linked.url_relative_to(page.file)}{match.group(2) or ""}"'

    return HREF.sub(to_page, html)
