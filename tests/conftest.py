"""pytest set-up: find the built module and the shared test vectors."""
import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
BUILD = pathlib.Path(os.environ.get("UNIHM_BUILD_DIR", ROOT / "build"))
sys.path.insert(0, str(BUILD / "python"))
sys.path.insert(0, str(ROOT / "tests"))
SHARED_TESTDATA = ROOT.parent / "shared" / "testdata"


@pytest.fixture(scope="session")
def cli():
    """Path of the built unihm-eval executable."""
    path = BUILD / "unihm-eval"
    if not path.exists():
        pytest.fail(f"{path} is missing: build first (bash scripts/setup.sh)")
    return str(path)


@pytest.fixture(scope="session")
def shared_testdata():
    """The developers' test vectors (SHARED_TESTDATA), or a skip that says why (a user's clone has none)."""
    if not SHARED_TESTDATA.is_dir():
        pytest.skip(f"shared test vectors not found at {SHARED_TESTDATA} (only the developers have them)")
    return SHARED_TESTDATA
