"""Fixtures every test folder shares (helpers: tests/support/)."""

import os

import pytest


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
