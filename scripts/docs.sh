#!/usr/bin/env bash
# Builds the reference site into build/docs/html: Doxygen XML of include/quavctl/ (read by
# breathe), then Sphinx from docs/ (myst-parser pages, autodoc of the installed package, furo)
# with every warning an error (-W --keep-going), then a check that every link of the pages to a
# repository file (../include/..., ../scripts/...) names a file that exists. Fails when any C++
# entity of include/quavctl/ has no doc comment (Doxygen's count; the list in
# build/docs/undocumented/warnings.txt). Links to other web
# sites are not checked: the build machines reach no network but the package registries.
#   bash scripts/docs.sh            (after scripts/setup.sh: .venv with the docs extra, doxygen)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$repo"
py="${PYTHON:-$repo/.venv/bin/python}"
out="$repo/build/docs"
mkdir -p "$out/doxygen"
command -v doxygen >/dev/null 2>&1 || { echo "docs: doxygen is missing (apt-get install doxygen; scripts/setup.sh does)" >&2; exit 1; }
QUAVCTL_DOXYGEN_OUT="$out/doxygen" doxygen docs/Doxyfile
# the same headers without EXTRACT_ALL: Doxygen's count of the C++ entities with no comment
mkdir -p "$out/undocumented"
{ cat docs/Doxyfile; echo "EXTRACT_ALL = NO"; echo "WARN_IF_UNDOCUMENTED = YES"; echo "GENERATE_XML = NO"; } |
  QUAVCTL_DOXYGEN_OUT="$out/undocumented" doxygen - >/dev/null 2>&1
undocumented="$(grep -c 'is not documented' "$out/undocumented/warnings.txt" || true)"
echo "docs: Doxygen XML in $out/doxygen/xml; C++ entities without a comment: $undocumented (list: $out/undocumented/warnings.txt)"
# every public class and function of include/quavctl/ is documented (#26), and stays so
if [ "$undocumented" != "0" ]; then
  echo "docs: FAILED: $undocumented C++ entities of include/quavctl/ have no doc comment (/// or ///<); the list is in $out/undocumented/warnings.txt" >&2
  exit 1
fi
QUAVCTL_DOXYGEN_XML="$out/doxygen/xml" "$py" -m sphinx -b html -W --keep-going -q -j 2 docs "$out/html"
"$py" "$repo/scripts/check_doc_links.py" docs README.md CHANGELOG.md
echo "docs: site in $out/html/index.html"
