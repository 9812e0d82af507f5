#!/usr/bin/env bash
# Set-up plus the whole test suite through ctest: the C++ tests, pytest, the API reference's build, and the
# pytest tests marked slow (COMPACTA_SLOW_TESTS, which a plain `ctest` skips).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cd build
export COMPACTA_SLOW_TESTS=1
ctest --output-on-failure -j"$(nproc)" "$@"
