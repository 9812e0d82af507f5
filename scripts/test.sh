#!/usr/bin/env bash
# Set-up plus the whole test suite: the C++ tests and pytest, both through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cd build
ctest --output-on-failure -j"$(nproc)" "$@"
