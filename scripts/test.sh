#!/usr/bin/env bash
# All tests: set up, build, then the Catch2 tests through ctest and the Python tests through pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
# PyTorch (python3-torch, about 600 MB) is the reference for the evaluator-network parity tests.
UNIHM_EXTRA_PACKAGES="python3-torch" bash scripts/setup.sh
status=0
(cd build && ctest --output-on-failure -j "$(nproc)") || status=1
UNIHM_BUILD_DIR="$PWD/build" /usr/bin/python3 -m pytest -q tests || status=1
exit $status
