"""The benchmark's references: the worker processes give what one process gives."""

import numpy as np

from tests.bench import references


def test_workers_return_the_jobs_results_in_order():
    jobs = [references.Job("calm", f, (48, 27), 8) for f in range(3)]
    jobs.append(references.Job("moving_light", 1, (48, 27), 8, near=5, floor=3))
    apart = references.compute(jobs, workers=2)
    here = references.compute(jobs, workers=1)
    assert len(apart) == len(here) == len(jobs)
    for (cov_a, err_a, noise_a, _), (cov_h, err_h, noise_h, _) in zip(apart, here, strict=True):
        np.testing.assert_array_equal(cov_a, cov_h)
        np.testing.assert_array_equal(err_a, err_h)
        assert noise_a == noise_h
