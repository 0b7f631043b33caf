"""Images: PNG output streamed by rows."""

import struct
import zlib
import numpy as np

from aerotrace.output.staged import StagedFile, writing


STRIP_PIXELS = 1 << 20     # pixels deflated at a time by save_png: its memory, whatever the image
COLOUR_TYPES = {3: 2, 4: 6}     # PNG colour types by channels: truecolour, truecolour with alpha


class PngWriter(StagedFile):
    """An 8-bit RGB (or RGBA) PNG written strip by strip, first row first, so
    that an image of any size needs memory for one strip only.  Rows take
    PNG's "Up" filter (the difference to the row above, PNG specification
    9.2), are deflated as they come (zlib's `effort`, 1 to 9) and written as
    IDAT chunks (staged: the target is replaced only when every row is in,
    and only with `replace`)."""

    def __init__(self, path, width, height, channels=3, effort=6, replace=False):
        super().__init__(path, ".png", replace)
        self.width, self.height, self.channels = int(width), int(height), int(channels)
        self._rows = 0
        self._above = np.zeros((self.width, self.channels), dtype=np.uint8)
        self._deflate = zlib.compressobj(effort)
        try:
            with writing(self.path):
                self._file = open(self.part, "wb")
                self._file.write(b"\x89PNG\r\n\x1a\n")
                self._chunk(b"IHDR", struct.pack(">IIBBBBB", self.width, self.height, 8,
                                                 COLOUR_TYPES[self.channels], 0, 0, 0))
        except BaseException:
            self.abandon()
            raise

    def write(self, rows):
        """The next (k, width, channels) uint8 rows."""
        rows = np.asarray(rows, dtype=np.uint8)
        if rows.shape[1:] != (self.width, self.channels) or self._rows + len(rows) > self.height:
            raise ValueError(f"rows of shape {rows.shape} do not continue a {self.width}x{self.height} "
                             f"image of {self.channels} channels")
        if not len(rows):
            return
        lines = np.empty((len(rows), 1 + self.channels * self.width), dtype=np.uint8)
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


def save_png(path, pixels, effort=6, replace=False):
    """A whole (h, w, 3 or 4) uint8 image as a PNG file, its first row first."""
    pixels = np.asarray(pixels)
    strip = max(1, STRIP_PIXELS // max(1, pixels.shape[1]))
    with PngWriter(path, pixels.shape[1], pixels.shape[0], pixels.shape[2], effort, replace) as png:
        for y in range(0, pixels.shape[0], strip):
            png.write(pixels[y:y + strip])
