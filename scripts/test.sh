#!/usr/bin/env bash
# All tests: set up, build, then the Catch2 tests through ctest and the Python tests through pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
# PyTorch (python3-torch, about 600 MB) is the reference for the evaluator-network parity tests;
# chromium renders the HTML report headless, texlive-latex-base/-recommended (booktabs) compile the LaTeX table.
UNIHM_EXTRA_PACKAGES="python3-torch python3-open3d python3-distributed chromium texlive-latex-base texlive-latex-recommended" bash scripts/setup.sh
status=0
(cd build && ctest --output-on-failure -j "$(nproc)") || status=1
UNIHM_BUILD_DIR="$PWD/build" /usr/bin/python3 -m pytest -q tests || status=1
exit $status
