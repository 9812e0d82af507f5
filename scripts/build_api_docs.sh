#!/usr/bin/env bash
# Builds the Python API reference (doc/api, Sphinx autodoc of py/compacta and the compiled _compacta) as HTML
# into BUILD/api/html, BUILD being $COMPACTA_BUILD or build/. Any Sphinx warning (a docstring that is not
# valid reStructuredText, a module that does not import) fails the build: ctest runs this as `api_docs`.
# Needs python3-sphinx (scripts/setup.sh installs it) and the built module (scripts/setup.sh builds it).
set -euo pipefail
cd "$(dirname "$0")/.."
build="$(realpath "${COMPACTA_BUILD:-build}")"
python=/usr/bin/python3   # Debian's, with numpy, scipy, h5py and Sphinx
[ -e "$build/python" ] || { echo "build_api_docs.sh: $build/python is missing: run scripts/setup.sh first"; exit 1; }
"$python" -c "import sphinx" 2> /dev/null || {
  echo "build_api_docs.sh: Sphinx is not installed (apt-get install python3-sphinx)"; exit 1; }

# The per-module pages are generated into a copy of doc/api, so the source tree stays as checked in. Always
# a fresh build: an incremental one would not repeat the warnings of the pages it does not read again.
out="$build/api"
rm -rf "$out"
mkdir -p "$out"
cp -r doc/api "$out/source"
export PYTHONPATH="$build/python:$PWD/py${PYTHONPATH:+:$PYTHONPATH}"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
"$python" -m sphinx -b html -W --keep-going -q -d "$out/doctrees" "$out/source" "$out/html"
echo "built: $out/html/index.html"
