"""The benchmark's references: every scene's frames, computed before anything is timed,
in worker processes (numpy only, no bpy, so a worker never touches the GPU).

The samples go where the reference's noise is: ``spatial``^2 a run in a pixel the
pilot saw lit, ``near``^2 within 2 pixels of one, ``floor``^2 elsewhere.  Measured on
each scene's first frame at 320x180 (a 48^2 reference): the open sea's 1,092 lit
pixels hold 84 % of its light, the 1,855 near them 15 %, the other 33,900 candidates
0.15 %; the optimal split (samples in proportion to the square root of a tier's light
over its pixel count) asks for about a third and a 130th of the lit pixels' samples,
and the moving light and the grazing sun ask for much the same.  The full
configuration sizes each scene for a noise under 2 %: measured 1.8 % (glitter),
1.3 % (moving light), 1.6 % (grazing) and 0.5 % (calm), in 24 minutes of one core
(12 on two).  A worker runs one BLAS thread: the workers fill the cores already.
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, fields, is_dataclass
from pathlib import Path

import numpy as np

from addon.core.reference import reference
from addon.core.scenes import SCENES

ROOT = Path(__file__).resolve().parents[2]
CORE = ROOT / "addon" / "core"
# computed references, keyed on the job and on the code that computes them (ignored by git;
# GLINT_REFERENCE_CACHE set but empty is the default too, not the working directory)
CACHE = Path(os.environ.get("GLINT_REFERENCE_CACHE")
             or ROOT / "tests" / "bench" / "results" / "references")


def core_closure(names) -> list[str]:
    """The core modules ``names`` import at module level, directly or not, themselves
    included.  An import inside a function serves that function alone (the brute force's
    environment pass, ``reference.environment_reference``, imports the environment's
    code), which a cached coverage reference never runs: it would tie the cache to code
    the coverage does not read."""
    seen, todo = set(), list(names)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        for node in ast.parse((CORE / f"{name}.py").read_text()).body:
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module:
                    todo.append(node.module.split(".")[0])
                else:
                    todo += [a.name for a in node.names]
    return sorted(seen)


def reference_digest() -> str:
    """SHA-256 of the code a reference depends on: the brute force and every core module
    it imports.  The scene's own numbers are in the key apart (``scene_fingerprint``), so
    that adding or editing one scene leaves every other scene's references valid."""
    digest = hashlib.sha256()
    for name in core_closure(["reference"]):
        digest.update(name.encode() + b"\0" + (CORE / f"{name}.py").read_bytes())
    return digest.hexdigest()


def _feed(digest, value) -> None:
    """Every number of ``value`` (dataclasses, arrays, sequences, scalars) into ``digest``,
    exactly (the bytes of float64 arrays, the repr of scalars)."""
    if is_dataclass(value):
        for f in fields(value):
            digest.update(f.name.encode() + b"=")
            _feed(digest, getattr(value, f.name))
    elif isinstance(value, np.ndarray):
        digest.update(str(value.dtype).encode() + repr(value.shape).encode() + value.tobytes())
    elif isinstance(value, (tuple, list)):
        digest.update(b"(")
        for item in value:
            _feed(digest, item)
        digest.update(b")")
    else:
        digest.update(repr(value).encode() + b";")


def scene_fingerprint(name: str, frame: int) -> str:
    """SHA-256 of what the reference of scene ``name`` at ``frame`` reads: its waves, light,
    camera and shutter, as numbers (whatever code produced them)."""
    digest = hashlib.sha256()
    _feed(digest, SCENES[name]().at_frame(frame))
    return digest.hexdigest()


def cache_path(job: Job, digest: str) -> Path:
    key = hashlib.sha256(json.dumps([asdict(job), digest, scene_fingerprint(job.scene,
                                                                            job.frame)],
                                    sort_keys=True).encode())
    return CACHE / f"{job.scene}-{job.frame}-{key.hexdigest()[:20]}.npz"


@dataclass(frozen=True)
class Job:
    scene: str
    frame: int
    size: tuple
    spatial: int
    near: int | None = None
    floor: int | None = None


def frame_reference(job: Job):
    """(coverage, stderr, noise, seconds) of one frame's reference."""
    start = time.perf_counter()
    shot = SCENES[job.scene]().at_frame(job.frame)
    ref = reference(shot.waves, shot.camera(*job.size), shot.light, shot.t0, shot.t1,
                    spatial=job.spatial, temporal=8, near=job.near, floor=job.floor,
                    seed=job.frame)
    return ref.coverage, ref.stderr, ref.noise, time.perf_counter() - start


def compute(jobs, workers=None, cache=True):
    """Every job's :func:`frame_reference`, in order: from the cache where the same job was
    computed by the same code (``reference_digest``), the rest on ``workers`` processes
    (default: the machine's cores), then cached."""
    digest = reference_digest()
    paths = [cache_path(job, digest) for job in jobs]
    todo = [i for i, path in enumerate(paths) if not (cache and path.is_file())]
    fresh = dict(zip(todo, compute_fresh([jobs[i] for i in todo], workers), strict=True))
    out = []
    for i, path in enumerate(paths):
        if i in fresh:
            result = fresh[i]
            if cache:
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp = path.with_name(path.name + ".tmp.npz")
                np.savez(tmp, coverage=result[0], stderr=result[1], noise=result[2],
                         seconds=result[3])
                tmp.replace(path)
        else:
            with np.load(path) as f:
                result = (f["coverage"], f["stderr"], float(f["noise"]), float(f["seconds"]))
        out.append(result)
    return out


def compute_fresh(jobs, workers=None):
    """Every job's :func:`frame_reference`, in order, on ``workers`` processes (default:
    the machine's cores).  A worker is a fresh ``python -m tests.bench.references``
    (multiprocessing's spawn would re-import the bench, and with it bpy); it takes every
    ``workers``-th job, which balances the scenes' frames, and leaves its results in a
    temporary folder."""
    if not jobs:
        return []
    workers = min(len(jobs), workers or os.cpu_count() or 1)
    if workers <= 1:
        return [frame_reference(job) for job in jobs]
    # one BLAS thread a worker: the workers already fill the cores, and two threads each
    # on two cores ran the open sea's sampler about 13 % slower in total
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    with tempfile.TemporaryDirectory() as tmp:
        procs = []
        for w in range(workers):
            mine = [[i, asdict(jobs[i])] for i in range(w, len(jobs), workers)]
            proc = subprocess.Popen([sys.executable, "-m", "tests.bench.references", tmp],
                                    cwd=ROOT, stdin=subprocess.PIPE, text=True, env=env)
            proc.stdin.write(json.dumps(mine))
            proc.stdin.close()
            procs.append(proc)
        failed = [proc.args for proc in procs if proc.wait() != 0]
        if failed:
            raise RuntimeError(f"a reference worker failed: {failed}")
        out = []
        for i in range(len(jobs)):
            with np.load(Path(tmp) / f"{i}.npz") as f:
                out.append((f["coverage"], f["stderr"], float(f["noise"]), float(f["seconds"])))
        return out


def main(folder) -> int:
    for i, spec in json.load(sys.stdin):
        coverage, stderr, noise, seconds = frame_reference(Job(**dict(spec, size=tuple(
            spec["size"]))))
        np.savez(Path(folder) / f"{i}.npz", coverage=coverage, stderr=stderr, noise=noise,
                 seconds=seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
