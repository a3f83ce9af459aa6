"""The benchmark's references: the worker processes give what one process gives."""

import numpy as np

from tests.bench import references


def test_workers_return_the_jobs_results_in_order():
    jobs = [references.Job("calm", f, (48, 27), 8) for f in range(3)]
    jobs.append(references.Job("moving_light", 1, (48, 27), 8, near=5, floor=3))
    apart = references.compute(jobs, workers=2, cache=False)
    here = references.compute(jobs, workers=1, cache=False)
    assert len(apart) == len(here) == len(jobs)
    for (cov_a, err_a, noise_a, _), (cov_h, err_h, noise_h, _) in zip(apart, here, strict=True):
        np.testing.assert_array_equal(cov_a, cov_h)
        np.testing.assert_array_equal(err_a, err_h)
        assert noise_a == noise_h


def test_the_cache_returns_what_was_computed_and_follows_the_code(tmp_path, monkeypatch):
    """A cached reference is the one computed; another job, or other reference code,
    misses the cache (``reference_digest``)."""
    monkeypatch.setattr(references, "CACHE", tmp_path)
    jobs = [references.Job("calm", 0, (32, 18), 6)]
    fresh = references.compute(jobs, workers=1, cache=False)
    first = references.compute(jobs, workers=1)
    assert len(list(tmp_path.glob("*.npz"))) == 1
    again = references.compute(jobs, workers=1)
    np.testing.assert_array_equal(first[0][0], fresh[0][0])
    np.testing.assert_array_equal(again[0][0], first[0][0])
    assert again[0][3] == first[0][3]  # the seconds of the run that computed it
    references.compute([references.Job("calm", 1, (32, 18), 6)], workers=1)
    assert len(list(tmp_path.glob("*.npz"))) == 2
    monkeypatch.setattr(references, "reference_digest", lambda: "other code")
    references.compute(jobs, workers=1)
    assert len(list(tmp_path.glob("*.npz"))) == 3


def test_the_digest_covers_what_the_reference_imports():
    """The coverage reference's code: the brute force and what it imports at module
    level; the environment pass's lazy import is not in it, nor Glint's own code."""
    names = references.core_closure(["reference"])
    assert {"reference", "geometry", "waves"} <= set(names)
    assert not {"environment", "method", "table", "rdf", "arc", "scenes"} & set(names)
    assert set(references.core_closure(["scenes"])) >= {"scenes", "spectrum", "environment"}


def test_the_key_follows_each_scene_s_own_numbers(monkeypatch):
    """A scene's references are keyed on its numbers (``scene_fingerprint``): another
    scene's change leaves them, a change of its own misses them."""
    from dataclasses import replace

    from addon.core import scenes
    job = references.Job("calm", 0, (32, 18), 6)
    other = references.Job("glitter", 0, (32, 18), 6)
    before = references.cache_path(job, "code"), references.cache_path(other, "code")
    assert references.cache_path(job, "other code") != before[0]
    calm = scenes.SCENES["calm"]
    monkeypatch.setitem(references.SCENES, "calm", lambda: replace(calm(), fov=calm().fov * 1.01))
    assert references.cache_path(job, "code") != before[0]
    assert references.cache_path(other, "code") == before[1]
