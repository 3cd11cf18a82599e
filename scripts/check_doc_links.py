"""Check the links of the documentation pages that point into the repository.

    python scripts/check_doc_links.py docs [README.md CHANGELOG.md ...]

Every Markdown link ``[text](target)`` of the pages given (a folder: its ``*.md``, recursively)
whose target is not a web address must name a file or folder that exists, relative to the
page; ``#anchor`` parts are left to Sphinx (it checks the anchors of the site's own pages).
Links to other web sites (http, https, mailto) are NOT checked: the machines that build the
docs reach no network but the package registries. Exit status 1 with one line per broken link.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)|!\[[^\]]*\]\(([^)\s]+)\)")
EXTERNAL = ("http://", "https://", "mailto:")


def broken_links(page: Path) -> list[str]:
    """The links of ``page`` to repository files that do not exist, as 'page:line: target'."""
    out = []
    in_code = False
    for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        if line.lstrip().startswith("```"):
            in_code = not in_code
            continue
        if in_code:
            continue
        for m in LINK.finditer(re.sub(r"`[^`]*`", "", line)):
            target = m.group(1) or m.group(2)
            if target.startswith(EXTERNAL) or target.startswith("#"):
                continue
            path = target.split("#", 1)[0]
            if path and not (page.parent / path).exists():
                out.append(f"{page}:{n}: {target}")
    return out


def main(args: list[str]) -> int:
    pages: list[Path] = []
    for a in args:
        p = Path(a)
        pages += sorted(p.rglob("*.md")) if p.is_dir() else [p]
    bad = [b for page in pages for b in broken_links(page)]
    for b in bad:
        print(f"broken link: {b}", file=sys.stderr)
    print(f"check_doc_links: {len(pages)} pages, {len(bad)} broken links to repository files "
          "(links to other web sites are not checked: no network)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
