"""The benchmark runs end to end (its smallest configuration) and writes its results."""

import json
import subprocess
import sys

import pytest

from tests.bake.conftest import ROOT

pytest.importorskip("bpy")


def test_bench_smoke_writes_summary_report_and_plots():
    out = subprocess.run([sys.executable, "-m", "tests.bench.bench", "--smoke"], cwd=ROOT,
                         capture_output=True, text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    results = ROOT / "tests" / "bench" / "results"
    summary = json.loads((results / "summary.json").read_text())
    headline = summary["headline"]
    assert set(headline) == {"overhead_vs_point", "equal_error_speedup", "rel_l2",
                             "flicker_ratio"}
    for scene, entry in summary["scenes"].items():
        assert 0 <= entry["reference_noise"] < 1
        glint = entry["methods"]["glint_full_elliptical"]
        assert glint["ms_per_frame"] > 0 and glint["rel_l2_coverage"] > 0
        assert headline["rel_l2"][scene] == glint["rel_l2_coverage"]
    assert (results / "report.md").read_text().startswith("# Glint benchmark")
    assert (results / "error_vs_time.png").stat().st_size > 1000
