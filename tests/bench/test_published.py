"""The published figures (docs/benchmark/, cited by the README and docs/) are one full
benchmark run of the code that is here: a change to addon/ or shaders/ fails this until
``make bench`` is run again and its results committed."""

import json

import pytest

from tests.bench import bench
from tests.bench.methods import PUBLISHED, ROOT, code_digest

SUMMARY = PUBLISHED / "summary.json"


@pytest.fixture(scope="module")
def summary():
    assert SUMMARY.is_file(), "no published benchmark: run make bench and commit docs/benchmark"
    return json.loads(SUMMARY.read_text())


def test_the_published_run_measured_this_code(summary):
    assert summary["config"] == "full"
    code = summary["code"]
    assert code["digest"] == code_digest(), (
        "addon/ or shaders/ changed since the published benchmark "
        f"(commit {code['commit']}): run make bench and commit docs/benchmark")
    assert code["commit"] and code["uncommitted_changes"] is False


def test_the_report_and_the_readme_table_come_from_the_summary(summary):
    assert (PUBLISHED / "report.md").read_text() == bench.report(summary)
    table = bench.headline_table(summary)
    readme = (ROOT / "README.md").read_text()
    assert table in readme, "the README's headline table is stale"
    # the claims under it, whatever the README's line breaks
    assert bench.headline_claims(summary) in " ".join(readme.split()), (
        "the README's claims under its table are stale: bench.headline_claims")
    for name in ("error_vs_time.png", *(f"strip_{s}.png" for s in summary["scenes"])):
        assert (PUBLISHED / name).stat().st_size > 1000, name


def test_the_claims_follow_the_figures(summary):
    """The claims' other branches: a scene past 512's error, two lower bounds, two scenes
    short of the target."""
    import copy

    changed = copy.deepcopy(summary)
    eqs = changed["headline"]["equal_error_speedup"]
    eqs["calm"] = {"samples": 700.0, "speedup": 90.0}
    cap = summary["halton_beyond_counts"][-1]
    for name in ("glitter", "moving_light"):
        eqs[name] = {"samples_at_least": cap, "speedup_at_least": 150.0}
    eqs["dusk"] = {"samples": 840.0, "speedup": 28.0}
    for name in ("grazing", "calm_lake"):  # over the target whatever the published run says
        eqs[name] = {"samples": 3000.0, "speedup": 120.0}
    changed["scenes"]["grazing"]["methods"]["halton_512"]["rel_l2_coverage"] = 0.0
    text = bench.headline_claims(changed)
    assert text.startswith(f"equals the strongest supersampler at 700 to more than {cap:,}")
    assert f"on {len(summary['scenes']) - 1} of its {len(summary['scenes'])} scenes" in text
    assert f"'s and the moving light's errors are below that of {cap:,}" in text
    assert text.endswith("The calm sea (90x) and the dusk (28x) are the scenes short of 100x")
    for eq in eqs.values():
        eq.pop("samples_at_least", None)
        eq["speedup"] = 120.0
    text = bench.headline_claims(changed)
    assert text.endswith("Every scene is at 100x or more.")
    assert f"reaches {cap:,} samples, so each figure is measured. Every" in text
