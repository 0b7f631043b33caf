"""H.264 video through PyAV, whose wheels ship FFmpeg with libx264: the
frames of a flyover as an MP4 at the flight's frame rate, frame for frame."""

import os
import tempfile
from fractions import Fraction
from pathlib import Path

from aerotrace.errors import UserError

CRF = 18            # x264's constant rate factor: visually lossless for rendered frames


class VideoWriter:
    """An MP4 written frame by frame into a temporary file beside the
    target, which replaces the target only when closed: a fault leaves no
    partial output."""

    def __init__(self, path, size, fps):
        try:
            import av
        except ImportError:
            raise UserError("--video needs PyAV: pip install av (or pip install 'aerotrace[video]')") from None
        self._av = av
        self.path = Path(path)
        fd, self._part = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".part.mp4", dir=self.path.parent)
        os.close(fd)
        self.rate = Fraction(fps).limit_denominator(1001)
        self.container = av.open(self._part, mode="w", format="mp4")
        self.stream = self.container.add_stream("libx264", rate=self.rate)
        self.stream.width, self.stream.height = size
        # 4:2:0 chroma needs even sides; odd sizes keep full chroma instead.
        self.stream.pix_fmt = "yuv420p" if size[0] % 2 == 0 and size[1] % 2 == 0 else "yuv444p"
        self.stream.options = {"crf": str(CRF)}
        self.frames = 0

    def write(self, rgb8):
        """The next frame: an (h, w, 3) uint8 sRGB image."""
        frame = self._av.VideoFrame.from_ndarray(rgb8, format="rgb24")
        frame.pts = self.frames
        frame.time_base = 1 / self.rate
        self.container.mux(self.stream.encode(frame))
        self.frames += 1

    def close(self):
        self.container.mux(self.stream.encode(None))
        self.container.close()
        os.replace(self._part, self.path)

    def abandon(self):
        self.container.close()
        os.unlink(self._part)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, trace):
        if kind is None:
            self.close()
        else:
            self.abandon()
