"""Sphinx configuration of the quavctl reference site (scripts/docs.sh builds it, warnings as errors).

The pages are the Markdown files of docs/ (myst-parser); the Python API comes from the
installed package (autodoc: the docstrings of quav_harness and of the quavctl bindings); the
C++ API from the headers under include/quavctl/ (Doxygen XML, read by breathe). Only links
inside the site are checked: the build machines reach no network but the package registries,
so external URLs are listed as not checked (``linkcheck_ignore``) rather than tried.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _version() -> str:
    text = (ROOT / "include" / "quavctl" / "version.hpp").read_text(encoding="utf-8")
    parts = [re.search(rf"#define QUAVCTL_VERSION_{k} (\d+)", text) for k in ("MAJOR", "MINOR", "PATCH")]
    return ".".join(m.group(1) if m else "0" for m in parts)


project = "quavctl"
author = "the quavctl developers"
copyright = "the quavctl developers (MIT licence)"
release = version = _version()

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "breathe",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "Doxyfile", "README.md"]
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]
# links that point out of docs/ (to the headers, tests, scripts of the repository) are not
# pages of the site: myst resolves them as plain links; docs.sh checks that each such file exists
suppress_warnings: list[str] = []

autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autoclass_content = "both"

breathe_projects = {"quavctl": os.environ.get("QUAVCTL_DOXYGEN_XML", str(ROOT / "build" / "docs" / "doxygen" / "xml"))}
breathe_default_project = "quavctl"
breathe_default_members = ("members",)

html_theme = "furo"
html_title = f"quavctl {release}"
html_static_path: list[str] = []

# No network on the build machines (only PyPI and Debian): external URLs are not checked.
linkcheck_ignore = [r"^https?://", r"^mailto:"]

# The docstrings write |x| for an absolute value (plain text, as the headers do); in
# reStructuredText |x| is a substitution. Escape the bars outside ``literals`` and roles.
_BAR = re.compile(r"(``.*?``|:[a-z:]+:`[^`]*`)|\|")


def _escape_bars(app: object, what: str, name: str, obj: object, options: object, lines: list[str]) -> None:
    for i, line in enumerate(lines):
        if "|" in line:
            lines[i] = _BAR.sub(lambda m: m.group(1) or r"\|", line)


def setup(app: object) -> None:
    app.connect("autodoc-process-docstring", _escape_bars)  # type: ignore[attr-defined]
