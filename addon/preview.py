"""PNG previews with no dependency beyond numpy: tone mapping, strips and contact sheets."""

from __future__ import annotations

import os
import struct
import tempfile
import zlib
from pathlib import Path

import numpy as np


def tone_map(linear, exposure=1.0, reinhard=False):
    """Scene-linear RGB to 8-bit sRGB-ish: exposure, clip (or Reinhard's x / (1 + x) for
    a bright sky), gamma 2.2."""
    x = np.maximum(np.asarray(linear, np.float64) * exposure, 0.0)
    x = np.clip(x / (1.0 + x) if reinhard else x, 0.0, 1.0) ** (1.0 / 2.2)
    return (x * 255.0 + 0.5).astype(np.uint8)


def write_png(path, rgb8, flip=True):
    """Write an (H, W, 3) uint8 image atomically; ``flip`` turns bottom-first rows top-first."""
    img = np.ascontiguousarray(rgb8[::-1] if flip else rgb8, dtype=np.uint8)
    height, width = img.shape[:2]
    raw = b"".join(b"\x00" + img[row].tobytes() for row in range(height))

    def chunk(tag, data):
        body = tag + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2,
                                                            0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "wb") as handle:
        handle.write(png)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def side_by_side(images, gap=4):
    """Join bottom-first (H, W, 3) images left to right with a dark gap."""
    height = max(im.shape[0] for im in images)
    parts = []
    for i, im in enumerate(images):
        if i:
            parts.append(np.full((height, gap, 3), 32, np.uint8))
        parts.append(im)
    return np.concatenate(parts, axis=1)


def stack(images, gap=4):
    """Join bottom-first images top to bottom, the first on top."""
    width = max(im.shape[1] for im in images)
    parts = []
    for i, im in enumerate(reversed(images)):
        if i:
            parts.append(np.full((gap, width, 3), 32, np.uint8))
        parts.append(im)
    return np.concatenate(parts, axis=0)
