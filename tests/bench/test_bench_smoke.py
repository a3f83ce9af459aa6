"""The benchmark runs end to end (``make bench-quick``'s configuration) and writes its
results."""

import json
import subprocess
import sys

import bpy  # noqa: F401  (pinned: its absence fails, it never skips)
import pytest

from tests.bench import bench
from tests.bench.methods import code_digest
from tests.support.blender import ROOT


@pytest.mark.heavy(300)  # seconds under make test (tests/conftest.py)
def test_bench_quick_writes_summary_report_and_plots(tmp_path):
    """``make bench-quick``'s run, into a folder of its own: a test never replaces the
    figures of a full run in tests/bench/results."""
    default = ROOT / "tests" / "bench" / "results" / "summary.json"
    before = default.stat().st_mtime_ns if default.is_file() else None
    out = subprocess.run([sys.executable, "-m", "tests.bench.bench", "--quick", "--out",
                          str(tmp_path)], cwd=ROOT, capture_output=True, text=True,
                         timeout=900, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    assert (default.stat().st_mtime_ns if default.is_file() else None) == before
    results = tmp_path
    summary = json.loads((results / "summary.json").read_text())
    headline = summary["headline"]
    assert set(headline) == {"overhead_vs_point", "equal_error_speedup", "rel_l2",
                             "flicker_ratio", "flicker_ratio_halton", "uncut", "viewport"}
    assert set(headline["uncut"]["rel_l2"]) == set(headline["viewport"]["rel_l2"]) == set(
        summary["scenes"])
    assert summary["code"]["digest"] == code_digest()
    for scene, entry in summary["scenes"].items():
        assert 0 <= entry["reference_noise"] < 1
        glint = entry["methods"]["glint_full_elliptical"]
        assert glint["ms_per_frame"] > 0 and glint["rel_l2_coverage"] > 0
        assert headline["rel_l2"][scene] == glint["rel_l2_coverage"]
        paired = entry["overhead"]["glint_full_elliptical"]["paired_ratio"]
        assert paired["min"] <= paired["q1"] <= paired["median"] <= paired["q3"] <= paired["max"]
        assert headline["overhead_vs_point"][scene] == paired["median"]
        # what the headline claims, recomputed from the methods: Glint beats point
        # sampling; the Halton samples named bracket Glint's error; the speedup is those
        # samples at the pass's paired time over Glint's
        methods = entry["methods"]
        assert glint["rel_l2_coverage"] < methods["point"]["rel_l2_coverage"], scene
        speed = headline["equal_error_speedup"][scene]
        errors = {int(k.split("_")[1]): v["rel_l2_coverage"] for k, v in methods.items()
                  if k.startswith("halton_")}
        target = glint["rel_l2_coverage"]
        # past the regular counts only where Glint beats the largest, and on only until
        # one reaches Glint's error
        beyond = {int(n): e for n, e in entry["halton_beyond"].items()}
        regular = bench.CONFIGS["quick"]["halton"]
        assert (len(beyond) > 0) == (errors[max(regular)] > target), scene
        assert list(beyond) == list(bench.CONFIGS["quick"]["halton_beyond"][:len(beyond)])
        assert all(beyond[n] > target for n in list(beyond)[:-1]), scene
        errors.update(beyond)
        if "samples" in speed:
            lo = max(n for n in errors if n < speed["samples"])
            hi = min(n for n in errors if n >= speed["samples"])
            assert errors[lo] > target >= errors[hi]
            assert all(errors[n] > target for n in errors if n < hi)
        elif "samples_at_least" in speed:
            assert all(e > target for e in errors.values())
        else:
            assert errors[min(errors)] <= target
        medians = {k: v["median"] for k, v in entry["timing"]["pass_ratio"].items()}
        halton = medians["halton_pass"]  # a pass among a draw's run of them
        samples = speed.get("samples", speed.get("samples_at_least",
                                                 speed.get("samples_at_most")))
        value = next(v for k, v in speed.items() if k.startswith("speedup"))
        assert value == pytest.approx(samples * halton / medians["glint_full_elliptical"])
        for name, m in methods.items():  # a method's time is its passes at its pass's ratio
            ratio = (halton if name.startswith("halton_") else
                     medians["grid_pass" if name.startswith("ss_") else name])
            assert m["ms_per_frame"] == pytest.approx(
                m["passes"] * ratio * entry["timing"]["point_ms"]["median"])
    cost = summary["cost_model"]["methods"]
    assert set(cost) == {"point", "glint_uncut", "glint_full_elliptical"}
    assert all(len(e["ms"]) == len(summary["cost_model"]["counts"]) for e in cost.values())
    assert (results / "report.md").read_text().startswith("# Glint benchmark")
    assert (results / "error_vs_time.png").stat().st_size > 1000


def test_a_rerun_without_results_says_so(tmp_path, capsys):
    """--retime and --skips rework a summary on disk: without one, a one-line error."""
    for flag in ("--retime", "--skips"):
        with pytest.raises(SystemExit) as exit_info:
            bench.main([flag, "--out", str(tmp_path)])
        assert exit_info.value.code == 2
        assert "no summary.json in" in capsys.readouterr().err


def test_the_report_shows_the_window_redraw_times():
    from tests.bench.bench import viewport_timing_lines
    timing = {"blender": "3.4.1", "gpu": "llvmpipe", "size": [1057, 667], "redraw_ms": {
        f"{n}_waves.{s}": {"median_ms": m, "p95_ms": p, "size": [1057, 667]}
        for n, s, m, p in ((32, "glint", 498.0, 656.0), (32, "off", 374.0, 397.0),
                           (64, "glint", 518.0, 778.0), (64, "off", 388.0, 393.0))}}
    lines = viewport_timing_lines(timing)
    assert "| 32 | 498 ms | 656 ms | 374 ms | 397 ms |" in lines
    assert "| 64 | 518 ms | 778 ms | 388 ms | 393 ms |" in lines
    assert "1057x667" in lines[1] and "3.4.1" in lines[1]
