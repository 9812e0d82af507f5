#!/usr/bin/env bash
# Set-up plus the main job: a default die compaction (deposited bed, cached) that prints its compaction
# curve and writes compaction.h5, then its statistics and figures.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
build/bin/compacta compact --out compaction.h5 "$@"
build/bin/compacta analyze compaction.h5 --json compaction.json --plots figures
