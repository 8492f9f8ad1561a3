#!/usr/bin/env bash
# The main job: set up, build, then run the embedded synthetic benchmark end to end.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p results
./build/unihm-eval demo --out results/demo.json "$@"
