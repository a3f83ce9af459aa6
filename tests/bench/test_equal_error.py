"""The equal-error point against the supersampler: the interpolation between two measured
counts, and the series going on past the regular counts (``bench.halton_beyond``)."""

import bpy  # noqa: F401  (pinned: its absence fails, it never skips)
import numpy as np
import pytest

from tests.bench import bench


def power_law(counts, c=2.0, p=0.6):
    return {n: c * n ** -p for n in counts}


def test_a_power_law_is_interpolated_exactly():
    """Between the two counts that bracket the target, the error is taken to fall as a
    power of the count: on an exact power law the samples found are exact."""
    errors = power_law((64, 128, 256, 512))
    target = 2.0 * 300.0 ** -0.6
    assert bench.equal_error(errors, target)["samples"] == pytest.approx(300.0, rel=1e-12)


def test_beyond_the_counts_and_before_the_first():
    errors = power_law((64, 128, 256, 512))
    assert bench.equal_error(errors, errors[512] / 2) == {"samples_at_least": 512}
    assert bench.equal_error(errors, errors[64] * 2) == {"samples_at_most": 64}
    # the first count at or below the target decides, whatever comes after it
    out = bench.equal_error({1: 0.5, 2: 0.4, 4: 0.45}, 0.42)
    assert 1.0 < out["samples"] < 2.0


class FakeSeries:
    """A frame's series whose image at n samples is the reference plus an error image
    of norm ``error(n)`` times the reference's; ``asked`` records the counts drawn."""

    def __init__(self, ref, error):
        self.ref, self.error, self.asked = ref, error, []

    def at(self, count):
        assert not self.asked or count > self.asked[-1], "a series only goes on"
        self.asked.append(count)
        bump = np.zeros_like(self.ref)
        bump[0, 0] = self.error(count) * np.linalg.norm(self.ref)
        return {"coverage": self.ref + bump}


def frames(error, count=3):
    rng = np.random.default_rng(5)
    refs = [rng.random((4, 6)) for _ in range(count)]
    return [FakeSeries(r, error) for r in refs], refs


def test_the_series_goes_on_until_it_reaches_the_target():
    error = lambda n: 3.0 * n ** -0.5  # noqa: E731
    series, refs = frames(error)
    target = error(3000)  # between 2048 and 4096
    out = bench.halton_beyond(series, refs, error(512), target, (1024, 2048, 4096, 8192))
    assert list(out) == ["1024", "2048", "4096"]
    for n, e in out.items():
        assert e == pytest.approx(error(int(n)), rel=1e-9)  # the frames' mean relative L2
    assert all(s.asked == [1024, 2048, 4096] for s in series)
    errors = {n: error(n) for n in (256, 512)} | {int(n): e for n, e in out.items()}
    assert bench.equal_error(errors, target)["samples"] == pytest.approx(3000.0, rel=1e-6)


def test_no_series_goes_on_where_glint_does_not_beat_the_largest_count():
    series, refs = frames(lambda n: 0.1)
    assert bench.halton_beyond(series, refs, 0.1, 0.2, (1024, 2048)) == {}
    assert bench.halton_beyond(series, refs, 0.1, 0.1, (1024, 2048)) == {}
    assert all(s.asked == [] for s in series)


def test_a_series_that_never_reaches_the_target_stops_at_the_last_count():
    series, refs = frames(lambda n: 0.3)
    out = bench.halton_beyond(series, refs, 0.3, 0.1, (1024, 2048))
    assert list(out) == ["1024", "2048"]
    errors = {512: 0.3} | {int(n): e for n, e in out.items()}
    assert bench.equal_error(errors, 0.1) == {"samples_at_least": 2048}


def test_the_headline_merges_the_counts_past_the_regular_ones():
    entry = {"methods": {"halton_256": {"rel_l2_coverage": 0.3},
                         "halton_512": {"rel_l2_coverage": 0.2},
                         "glint_full_elliptical": {"rel_l2_coverage": 0.1}},
             "halton_beyond": {"1024": 0.15, "2048": 0.09}}
    assert bench.halton_errors(entry) == {256: 0.3, 512: 0.2, 1024: 0.15, 2048: 0.09}
    assert bench.halton_errors({"methods": entry["methods"]}) == {256: 0.3, 512: 0.2}
