"""A cost map as a colour PNG for the page's overlay (no image library needed).

The encoder writes 8-bit RGBA, filter type 0 per row, one zlib-compressed IDAT chunk (PNG
specification, ISO/IEC 15948).  Values are coloured with a 256-entry look-up table of a
matplotlib colormap; cells that are exactly 0 (exclusion, outside everything) are transparent so
the map shows through.
"""

from __future__ import annotations

import struct
import zlib
from functools import lru_cache

import numpy as np


@lru_cache(maxsize=4)
def _lut(cmap: str) -> np.ndarray:
    from matplotlib import colormaps

    rgba = colormaps[cmap](np.linspace(0.0, 1.0, 256))
    return np.round(rgba * 255).astype(np.uint8)


def colour(values, cmap: str = "inferno", transparent_zero: bool = True) -> np.ndarray:
    """RGBA image (H, W, 4) uint8 of ``values`` in [0, 1]; rows and columns as given."""
    v = np.nan_to_num(np.asarray(values, float), nan=0.0)
    idx = np.clip(np.round(v * 255.0), 0, 255).astype(np.intp)
    img = _lut(cmap)[idx]
    if transparent_zero:
        img[..., 3] = np.where(v <= 0.0, 0, 255)
    return img


def encode_png(rgba: np.ndarray, level: int = 3) -> bytes:
    """Encode an (H, W, 4) uint8 RGBA image as PNG bytes."""
    img = np.ascontiguousarray(rgba, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 4:
        raise ValueError(f"expected an (H, W, 4) image, got shape {img.shape}")
    h, w = img.shape[:2]
    raw = np.empty((h, 1 + 4 * w), np.uint8)
    raw[:, 0] = 0                      # filter type 0 (None) on every row
    raw[:, 1:] = img.reshape(h, 4 * w)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)  # 8-bit RGBA, no interlace
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(raw.tobytes(), level)) + chunk(b"IEND", b""))
