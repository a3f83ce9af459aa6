"""The instruction-count profile (ir_profile.py): its probes still apply to the shaders and
compile, its count reads the JIT's lines only, and its shares add up.  valgrind itself is
not needed here (``make bench-profile`` runs it)."""

import numpy as np
import pytest

from tests.bench import ir_profile

ANNOTATED = """\
--------------------------------------------------------------------------------
2,507,744,874 (100.0%)  PROGRAM TOTALS
--------------------------------------------------------------------------------
69,903,038 ( 2.79%)  ./string/../memset-vec-unaligned-erms.S:__memset_avx2 [/usr/lib/libc.so.6]
41,164,912 ( 1.59%)  ???:0x000000000beb4000 [???]
39,341,683 ( 1.52%)  ???:llvm::LiveIntervalUnion::Query(unsigned) [/usr/lib/libLLVM.so]
24,463,189 ( 0.95%)  ???:0x00000000000b9d30 [/usr/lib/x86_64-linux-gnu/dri/swrast_dri.so]
       704 ( 0.00%)  ???:0x000000000b399ce0 [???]
"""


def test_the_count_sums_the_jit_code_alone():
    """Code with no object file is llvmpipe's JIT; the driver's and LLVM's own addresses
    name their library and are left out."""
    assert ir_profile.jit_instructions(ANNOTATED) == 41_164_912 + 704


def test_every_probe_still_applies_and_compiles():
    """A probe whose text has left the shader fails loudly (not a silent no-op that would
    read as a free piece), and each ablated shader compiles (in a process of its own:
    ``gl_timing.isolated``)."""
    from addon.render import source
    from tests.bench import gl_timing
    plain = source.stage_source("glint_frag.glsl")
    for name, (_method, subs) in ir_profile.stages().items():
        with ir_profile.patched_sources(subs):
            ablated = source.stage_source("glint_frag.glsl")
        assert (ablated != plain) == bool(subs), name
    assert source.stage_source("glint_frag.glsl") == plain  # restored
    with pytest.raises(ValueError, match="no longer holds"):
        with ir_profile.patched_sources([("method_lib.glsl", "no such text", "x")]):
            source.stage_source("glint_frag.glsl")
    out = gl_timing.isolated(
        "from addon.core.scenes import SCENES\n"
        "from tests.bench import ir_profile\n"
        "from tests.bench.gl_timing import GLRenderer\n"
        "from tests.bench.methods import method_frames\n"
        "try:\n"
        "    gl = GLRenderer(8, 8)\n"
        "except Exception as error:\n"
        "    print(error)\n"
        "    sys.exit(3)\n"
        "for name, (method, subs) in ir_profile.stages().items():\n"
        "    with ir_profile.patched_sources(subs):\n"
        "        gl.programs.clear()\n"
        "        gl.prepare(method_frames(SCENES['calm'](), method, (8, 8))[0])()\n")
    # no OpenGL context is a failure, not a skip: make test installs what it needs
    assert out.returncode != 3, f"no OpenGL context: {out.stdout.strip()}"
    assert out.returncode == 0, out.stderr[-2000:]


def test_the_shares_split_the_extra_whole():
    rng = np.random.default_rng(1)
    counts = {"point": 100.0, "circular": 160.0, "uncut": 170.0, "glint": 200.0}
    counts.update({f"circular_without_{name}": 160.0 - rng.uniform(0, 5)
                   for name in ir_profile.ABLATIONS})
    out = ir_profile.shares(counts)
    assert out["extra"] == 100.0 and out["ratio"] == 2.0
    assert out["pieces"]["cells"] == pytest.approx(0.3)
    assert out["pieces"]["elliptical"] == pytest.approx(0.1)
    assert sum(out["pieces"].values()) == pytest.approx(1.0)
    assert len(ir_profile.table({"scenes": {"calm": {"counts": counts, **out}}})) == 3


def test_a_piece_that_costs_nothing_reads_0_not_minus_0():
    """A probe can save a few instructions less than nothing (the compiler's scheduling):
    its share rounds to 0 %, printed without a sign."""
    counts = {"point": 100.0, "circular": 160.0, "uncut": 170.0, "glint": 200.0}
    counts.update({f"circular_without_{name}": 160.001 for name in ir_profile.ABLATIONS})
    out = ir_profile.shares(counts)
    row = ir_profile.table({"scenes": {"calm": {"counts": counts, **out}}})[-1]
    assert "| 0 % |" in row and "-0" not in row


def test_without_valgrind_it_says_so(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(ir_profile.shutil, "which", lambda tool: None)
    assert ir_profile.main(["--scenes", "calm", "--out", str(tmp_path)]) == 2
    assert "valgrind is missing" in capsys.readouterr().err
    assert not (tmp_path / "ir_profile.json").exists()


def test_the_benchmark_report_shows_a_profile_beside_its_results(tmp_path):
    """``make bench`` picks up an ir_profile.json in its results folder (here the last full
    run's summary with a made-up profile)."""
    import json

    from tests.bench import bench
    from tests.bench.methods import PUBLISHED, code_state
    assert bench.instruction_profile(tmp_path) is None
    counts = {"point": 100.0, "circular": 160.0, "uncut": 170.0, "glint": 200.0}
    counts.update({f"circular_without_{name}": 155.0 for name in ir_profile.ABLATIONS})
    profile = {"size": [64, 36], "scenes": {"calm": {"counts": counts,
                                                     **ir_profile.shares(counts)}},
               "code": {"digest": "of other code"}}
    (tmp_path / "ir_profile.json").write_text(json.dumps(profile))
    assert bench.instruction_profile(tmp_path) is None  # a profile of other code: left out
    profile["code"] = code_state()
    (tmp_path / "ir_profile.json").write_text(json.dumps(profile))
    summary = json.loads((PUBLISHED / "summary.json").read_text())
    summary["instruction_profile"] = bench.instruction_profile(tmp_path)
    text = bench.report(summary)
    assert "Where Glint's extra work goes, counted" in text
    assert "| calm | 0 | 0 | 2.00 | 30 % | 10 % |" in text
