"""EXR frames: written atomically, read back for their header, recognised as Glint's."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import OpenEXR

MARK = "glint.version"  # a file whose header carries this was written by Glint


def write(path: Path, channels: dict, attributes: dict, half: bool = False) -> None:
    """Write (H, W) bottom-first arrays as a top-first, ZIP-compressed scanline EXR.

    The file appears under its name only when complete: it is written to a
    temporary name in the same folder and renamed, so a kill at any instant
    leaves either the old file, the new one, or a ``.tmp`` that is not an EXR.
    """
    dtype = np.float16 if half else np.float32
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    header.update({key: str(value) for key, value in attributes.items()})
    data = {name: np.ascontiguousarray(np.asarray(arr)[::-1], dtype=dtype)
            for name, arr in channels.items()}
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with OpenEXR.File(header, data) as exr:
            exr.write(str(tmp))
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def read_header(path: Path) -> dict | None:
    """The string attributes of an EXR, or None when it is not a readable EXR."""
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
    with OpenEXR.File(str(path), separate_channels=True) as exr:
        header = {k: v for k, v in exr.header().items() if isinstance(v, str)}
        channels = {name: np.array(ch.pixels)[::-1] for name, ch in exr.channels().items()}
    return channels, header


def is_glints(path: Path) -> bool:
    header = read_header(path)
    return header is not None and MARK in header
