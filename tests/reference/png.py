"""PNG checks shared by the plot tests: a real, non-blank image of a useful size."""

from __future__ import annotations

import struct
from pathlib import Path

import matplotlib.image as mpimg

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MIN_WIDTH, MIN_HEIGHT = 800, 600


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) in pixels from the IHDR chunk; asserts the PNG signature."""
    head = Path(path).read_bytes()[:24]
    assert head[:8] == PNG_SIGNATURE, f"{path} is not a PNG"
    assert head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def assert_png(path: Path) -> None:
    """The file is a PNG larger than 800 x 600 px with something drawn on it."""
    path = Path(path)
    assert path.is_file()
    width, height = png_size(path)
    assert width > MIN_WIDTH and height > MIN_HEIGHT
    pixels = mpimg.imread(path)
    assert pixels.shape[:2] == (height, width)
    # something was drawn: the image is not a single flat colour
    assert pixels.std() > 0.01
