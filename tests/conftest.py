import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session", autouse=True)
def fresh_table_cache_under_ci(tmp_path_factory):
    """Under CI (``CI`` set, as .ci/run does) the table cache is a folder of this run's
    temporary tree: every table the suite uses is computed by the code under test, and
    nothing outside the run is read or written.  The CLI's subprocesses inherit it."""
    if not os.environ.get("CI"):
        yield None
        return
    folder = tmp_path_factory.mktemp("glint-cache")
    previous = os.environ.get("GLINT_CACHE_DIR")
    os.environ["GLINT_CACHE_DIR"] = str(folder)
    yield folder
    if previous is None:
        os.environ.pop("GLINT_CACHE_DIR", None)
    else:
        os.environ["GLINT_CACHE_DIR"] = previous
