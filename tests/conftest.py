"""Fixtures every test folder shares (helpers: tests/support/)."""

import os

import pytest


def pytest_collection_modifyitems(config, items):
    """The heavy tests first, the longest first: pytest-xdist hands the first tests out
    one to a worker in turn and the rest as workers come free, so that started last, one
    of them kept a worker busy minutes after the other had finished (make test's 2
    workers).  The order is the same in every worker, as xdist requires."""
    def seconds(item):
        mark = item.get_closest_marker("heavy")
        return mark.args[0] if mark else 0.0
    items.sort(key=seconds, reverse=True)  # stable: the rest keep their order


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


@pytest.fixture(scope="session")
def gpu_ready():
    """The gpu module, brought up by the add-on's own helper (llvmpipe here)."""
    from addon.render.context import ensure_gpu
    return ensure_gpu()


@pytest.fixture
def registered():
    """The add-on freshly registered for one test, and the previous state restored."""
    import addon
    from addon.props import GlintOcean
    was = GlintOcean.is_registered
    if was:
        addon.unregister()
    addon.register()
    yield addon
    addon.unregister()
    if was:
        addon.register()


@pytest.fixture
def empty_file(registered):
    import bpy  # pinned (requirements.txt): its absence fails, it never skips
    bpy.ops.wm.read_homefile(use_empty=True)
    yield bpy.context.scene


@pytest.fixture(scope="session")
def blend(tmp_path_factory):
    from tests.support.blender import build_blend
    return build_blend(tmp_path_factory.mktemp("blend") / "sea.blend")
