#!/usr/bin/env bash
# Sets everything up, then reproduces the paper's comparison (section 4) on the reduced model.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh build
./build/cats compare scenarios/paper.toml "$@"
