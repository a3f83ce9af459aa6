"""EXR frames: written atomically, read back for their header, recognised as Glint's.

The OpenEXR module is imported here, by the functions that read or write a file,
and nowhere at registration: the extension bundles its wheel for four platforms,
and where none fits, the viewport still works and only a bake says why it cannot.
"""

from __future__ import annotations

import os
import platform
import sys
import tomllib
from functools import cache
from importlib.util import find_spec
from pathlib import Path

import numpy as np

from .scene import GlintInputError

MARK = "glint.version"  # a file whose header carries this was written by Glint


class ExrUnavailable(GlintInputError):
    """OpenEXR cannot be imported: no bundled wheel fits this platform."""


@cache
def available() -> bool:
    """Whether OpenEXR can be imported, without importing it (for the panel)."""
    return find_spec("OpenEXR") is not None


def missing_message() -> str:
    manifest = tomllib.loads((Path(__file__).with_name("blender_manifest.toml")).read_text())
    return (f"OpenEXR is not available on this platform ({sys.platform}, "
            f"{platform.machine()}); the extension bundles it for "
            f"{', '.join(manifest['platforms'])}. Bakes need it; the viewport works "
            "without it")


def require():
    """The OpenEXR module, or ExrUnavailable naming the platforms it ships for."""
    try:
        import OpenEXR
    except ImportError as err:
        raise ExrUnavailable(missing_message()) from err
    return OpenEXR


FULL_FLOAT = "Depth.Z"  # depth stays 32-bit in a half-float file (any layer), as Blender's

# Blender's EXR codecs (ImageFormatSettings.exr_codec), by its names: (OpenEXR's name,
# what it keeps).  ZIP is Blender's default; docs/performance.md measures each one.
CODECS = {
    "ZIP": ("ZIP_COMPRESSION", "lossless, 16 scanlines a block (Blender's default)"),
    "ZIPS": ("ZIPS_COMPRESSION", "lossless, one scanline a block"),
    "PIZ": ("PIZ_COMPRESSION", "lossless wavelet, best on grainy images"),
    "RLE": ("RLE_COMPRESSION", "lossless run lengths: fastest, larger files"),
    "NONE": ("NO_COMPRESSION", "uncompressed"),
    "PXR24": ("PXR24_COMPRESSION", "lossy: 32-bit floats rounded to 24 bits"),
    "B44": ("B44_COMPRESSION", "lossy, on half floats only"),
    "B44A": ("B44A_COMPRESSION", "lossy, on half floats only; flat areas smaller"),
    "DWAA": ("DWAA_COMPRESSION", "lossy DCT, 32 scanlines a block"),
    "DWAB": ("DWAB_COMPRESSION", "lossy DCT, 256 scanlines a block"),
}


class ExrWriteError(GlintInputError):
    """A frame could not be written (a full disk, a folder that takes no files)."""


def write(path: Path, channels: dict, attributes: dict, half: bool = False,
          codec: str = "ZIP") -> None:
    """Write (H, W) bottom-first arrays as a top-first scanline EXR compressed with
    ``codec`` (``CODECS``; ``half``: 16-bit floats but for ``FULL_FLOAT``), on as many
    threads as the machine has cores.  Safe to call from another thread than bpy's.

    The file appears under its name only when complete: it is written to a
    temporary name in the same folder and renamed, so a kill at any instant
    leaves either the old file, the new one, or a ``.tmp`` that is not an EXR.
    """
    OpenEXR = require()
    if codec not in CODECS:
        raise GlintInputError(f"unknown EXR codec {codec!r}; use one of {', '.join(CODECS)}")
    if OpenEXR.global_thread_count() < (os.cpu_count() or 1):
        OpenEXR.set_global_thread_count(os.cpu_count() or 1)
    header = {"compression": getattr(OpenEXR, CODECS[codec][0]),
              "type": OpenEXR.scanlineimage}
    header.update({key: str(value) for key, value in attributes.items()})
    data = {name: np.ascontiguousarray(
                np.asarray(arr)[::-1],
                dtype=np.float16 if half and not name.endswith(FULL_FLOAT) else np.float32)
            for name, arr in channels.items()}
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with OpenEXR.File(header, data) as exr:
            exr.write(str(tmp))
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except (OSError, RuntimeError) as err:
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        reason = reason.replace(str(tmp), str(path)).rstrip(". ")
        raise ExrWriteError(f"cannot write {path}: {reason}; nothing was left there") from err
    finally:
        if tmp.exists():
            tmp.unlink()


def read_header(path: Path) -> dict | None:
    """The string attributes of an EXR, or None when it is not a readable EXR."""
    OpenEXR = require()
    try:
        if path.stat().st_size < 8:
            return None
        with open(path, "rb") as handle:
            if handle.read(4) != b"\x76\x2f\x31\x01":  # the EXR magic number
                return None
        with OpenEXR.File(str(path), header_only=True) as exr:
            # copy inside the block: the library empties its dicts on close
            return {k: v for k, v in exr.header().items() if isinstance(v, str)}
    except (OSError, RuntimeError, TypeError):
        return None


def read_channels(path: Path) -> tuple[dict, dict]:
    """(channels as bottom-first float arrays, string attributes) of an EXR."""
    OpenEXR = require()
    with OpenEXR.File(str(path), separate_channels=True) as exr:
        header = {k: v for k, v in exr.header().items() if isinstance(v, str)}
        channels = {name: np.array(ch.pixels)[::-1] for name, ch in exr.channels().items()}
    return channels, header


def is_glints(path: Path) -> bool:
    header = read_header(path)
    return header is not None and MARK in header


def one_layer(channels: dict) -> tuple[str, dict]:
    """(the layer, its channels as 'Pass.C') of a multilayer file's channels that all lie
    in one layer (LAYER.PASS.C, Blender's naming, which a bake writes)."""
    layers = {name.split(".", 1)[0] for name in channels}
    if len(layers) != 1 or any(name.count(".") != 2 for name in channels):
        raise ValueError(f"not one layer of LAYER.PASS.CHANNEL names: {sorted(channels)}")
    return layers.pop(), {name.split(".", 1)[1]: value for name, value in channels.items()}
