"""The forced-grid tool of docs/accuracy.md ("What limits the dusk")."""

import numpy as np
import pytest

from addon.core import method, rdf
from addon.core.scenes import SCENES
from tests.bench import forced_cells

SIZE = (64, 36)


@pytest.fixture(scope="module")
def dusk():
    return SCENES["dusk"]()


def test_one_cell_a_pixel_is_the_uncut_pixel(dusk):
    uncut = method.render(dusk.waves, dusk.camera(*SIZE), dusk.light, dusk.t0, dusk.t1,
                          method.Settings("FULL_ELLIPTICAL", refine=1))["coverage"]
    assert np.count_nonzero(uncut > 1e-3) > 20
    np.testing.assert_allclose(forced_cells.render(dusk, SIZE, 1, 1), uncut, rtol=0,
                               atol=1e-9 * uncut.max())


def test_the_grid_is_forced_and_then_given_back(dusk):
    original = rdf.cell_counts
    one, two = forced_cells.render(dusk, SIZE, 1, 1), forced_cells.render(dusk, SIZE, 2, 1)
    assert rdf.cell_counts is original
    assert np.abs(two - one).max() > 1e-3 * one.max()


@pytest.mark.parametrize("text", ["32", "0x4", "ax4", "4x-1"])
def test_a_bad_grid_is_refused(text, capsys):
    with pytest.raises(SystemExit) as exit_:
        forced_cells.main(["dusk", text])
    assert exit_.value.code == 2
    assert "ALONGxACROSS" in capsys.readouterr().err


def test_points_replace_only_the_lit_cells(dusk):
    original = method._cell_coverage
    plain = forced_cells.render(dusk, SIZE, 4, 1)
    none = {}
    np.testing.assert_array_equal(forced_cells.render(dusk, SIZE, 4, 1, (2, 2), 2.0, none),
                                  plain)  # no cell's coverage is over 2
    assert none["points"] == 0 and none["cells"] > 0
    counts = {}
    pointed = forced_cells.render(dusk, SIZE, 4, 1, (2, 2), 1e-4, counts)
    assert method._cell_coverage is original
    assert counts["cells"] == none["cells"] and 0 < counts["points"] <= 4 * counts["cells"]
    assert counts["points"] % 4 == 0
    assert np.abs(pointed - plain).max() > 1e-3 * plain.max()
    assert abs(pointed.sum() / plain.sum() - 1.0) < 0.1  # the same light, roughly
