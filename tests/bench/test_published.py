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
    assert table in (ROOT / "README.md").read_text(), "the README's headline table is stale"
    for name in ("error_vs_time.png", *(f"strip_{s}.png" for s in summary["scenes"])):
        assert (PUBLISHED / name).stat().st_size > 1000, name
