"""The GLSL twin's constants have one source, in Python (``render.source.constants``)."""

import re

from addon.core import arc, environment, method, optics, rdf, supersample, table
from addon.render import source


def test_no_shader_defines_a_constant_that_python_emits():
    emitted = set(re.findall(r"^#define (\w+) ", source.constants(), re.M))
    glsl = {p.name: p.read_text() for p in source.shader_dir().glob("*.glsl")}
    defined = {name: set(re.findall(r"^\s*#define (\w+)", text, re.M))
               for name, text in glsl.items()}
    assert not {f: d & emitted for f, d in defined.items() if d & emitted}
    used = set(re.findall(r"\b[A-Z][A-Z0-9_]+\b", "\n".join(glsl.values())))
    # nothing emitted for no one (a flag may only steer the CPU side: FLAG_TEMPORAL)
    values = {n for n in emitted if not n.startswith("FLAG_")}
    assert values <= used, values - used


def test_every_flag_and_shared_value_is_emitted_as_python_holds_it():
    text = source.constants()
    values = dict(re.findall(r"^#define (\w+) (.+)$", text, re.M))
    for name, bit in source.FLAGS.items():
        assert int(values[f"FLAG_{name.upper()}"]) == bit
    for name, value in (("WATER_INDEX", optics.WATER_INDEX), ("SUPPORT_K", table.SUPPORT_K),
                        ("REFINE_FROM", method.REFINE_FROM), ("FAINT", method.FAINT),
                        ("REFINE_FULL", method.REFINE_FULL), ("ROUND", rdf.ROUND),
                        ("COVARIANCE_EPS", method.COVARIANCE_EPS), ("ZERO_ARC", arc.ZERO_ARC),
                        ("MAX_TAPS", environment.MAX_TAPS),
                        ("HASH_SCALE", supersample.HASH_SCALE)):
        assert float(values[name]) == value, name
    assert len(set(source.FLAGS.values())) == len(source.FLAGS)
    assert all(bit & (bit - 1) == 0 for bit in source.FLAGS.values())
