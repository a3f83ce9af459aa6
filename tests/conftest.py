import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session", autouse=True)
def _table_cache(tmp_path_factory):
    """Keep the lookup-table cache inside the user's cache unless a test overrides it."""
    os.environ.setdefault("GLINT_CACHE_DIR", str(Path.home() / ".cache" / "glint"))
    yield
