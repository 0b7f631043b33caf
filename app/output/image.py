"""Images: the rendered frame, and PNG output streamed by rows."""

import struct
import zlib
from dataclasses import dataclass

import numpy as np

from aerotrace.output.color import to_srgb8
from aerotrace.output.staged import StagedFile, writing


@dataclass
class Frame:
    """A rendered image: linear RGB (h, w, 3) float32, top row first, and the
    number of segments tested for each pixel (averaged over its samples)."""

    rgb: np.ndarray
    tested: np.ndarray

    def srgb8(self):
        return to_srgb8(self.rgb)


class PngWriter(StagedFile):
    """An 8-bit RGB PNG written strip by strip, top row first, so that an image
    of any size needs memory for one strip only.  Rows take PNG's "Up" filter
    (the difference to the row above, PNG specification 9.2), are deflated as
    they come and written as IDAT chunks (staged: the target is replaced
    only when every row is in)."""

    def __init__(self, path, width, height):
        super().__init__(path, ".png")
        self.width, self.height = int(width), int(height)
        self._rows = 0
        self._above = np.zeros((self.width, 3), dtype=np.uint8)
        self._deflate = zlib.compressobj(6)
        try:
            with writing(self.path):
                self._file = open(self.part, "wb")
                self._file.write(b"\x89PNG\r\n\x1a\n")
                self._chunk(b"IHDR", struct.pack(">IIBBBBB", self.width, self.height, 8, 2, 0, 0, 0))
        except BaseException:
            self.abandon()
            raise

    def write(self, rows):
        """The next (k, width, 3) uint8 rows."""
        rows = np.asarray(rows, dtype=np.uint8)
        if rows.shape[1:] != (self.width, 3) or self._rows + len(rows) > self.height:
            raise ValueError(f"rows of shape {rows.shape} do not continue a {self.width}x{self.height} RGB image")
        if not len(rows):
            return
        lines = np.empty((len(rows), 1 + 3 * self.width), dtype=np.uint8)
        lines[:, 0] = 2                                          # filter type Up
        up = np.diff(rows, axis=0, prepend=self._above[None])    # uint8 arithmetic wraps mod 256, as PNG's does
        lines[:, 1:] = up.reshape(len(rows), -1)
        self._above = rows[-1].copy()
        self._rows += len(rows)
        self._chunk(b"IDAT", self._deflate.compress(lines.tobytes()))

    def _finish(self):
        if self._rows != self.height:
            self._drop()
            raise ValueError(f"{self._rows} of {self.height} rows written")
        self._chunk(b"IDAT", self._deflate.flush())
        self._chunk(b"IEND", b"")
        self._file.close()

    def _drop(self):
        if hasattr(self, "_file"):
            self._file.close()

    def _chunk(self, tag, data):
        if data or tag != b"IDAT":
            self._file.write(struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data)))


def save_png(path, srgb8):
    """A whole (h, w, 3) uint8 image as a PNG file."""
    srgb8 = np.asarray(srgb8)
    with PngWriter(path, srgb8.shape[1], srgb8.shape[0]) as png:
        png.write(srgb8)
