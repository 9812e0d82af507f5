#!/usr/bin/env bash
# Installs the Debian packages compacta needs (as root, only what is missing) and builds it into build/.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(cmake g++ make libcgal-dev libeigen3-dev libboost-dev libhdf5-dev libsuitesparse-dev libtbb-dev
          libgtest-dev googletest pybind11-dev python3-dev python3-pybind11 python3-numpy python3-scipy
          python3-h5py python3-pytest python3-matplotlib python3-distributed python3-tqdm
          python3-sphinx  # the API reference: scripts/build_api_docs.sh
          libopenblas0-pthread  # OpenBLAS: CHOLMOD's supernodal factorization is 5x faster than with reference BLAS
          python3-vtk9 chromium chromium-driver python3-selenium  # VTK export (ParaView); the viewer's browser test
          python3-ase python3-gsd)  # extended XYZ and GSD export (OVITO, HOOMD-blue)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
command -v npm > /dev/null || missing+=(nodejs npm)  # npm fetches three.js and esbuild for the viewer bundle
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE="${CMAKE_BUILD_TYPE:-Release}" > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j"$(nproc)" >> build.log 2>&1 || { tail -n 60 build.log; exit 1; }
scripts/build_viewer.sh >> build.log 2>&1 || { tail -n 30 build.log; exit 1; }
echo "built: build/bin/compacta, build/viewer/viewer.js"
