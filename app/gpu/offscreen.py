"""The offscreen path: an image of any size traced tile by tile into one
target and read back in strips of rows, top first, each pixel the average of
its n x n rays (supersampling)."""

import numpy as np

from aerotrace.gpu.passes import Target

DEFAULT_TILE = 2048        # pixels per side of one offscreen pass
STRIP_PIXELS = 1 << 22     # output pixels per strip of a streamed image


class Offscreen:
    def __init__(self, ctx, tile=DEFAULT_TILE):
        max_size = ctx.info["GL_MAX_TEXTURE_SIZE"]
        viewport = ctx.info.get("GL_MAX_VIEWPORT_DIMS", (max_size, max_size))
        self.ctx = ctx
        self.tile = int(min(tile, max_size, *viewport))
        self._target = None

    def strips(self, passes, width, height, n):
        """Trace a width x height image of n x n rays per pixel with the passes of a frame:
        (top row, rgb, tested) per strip, rows top first.  A strip holds at
        most STRIP_PIXELS pixels, so an image of any size passes through a
        bounded amount of memory."""
        step = max(self.tile // n, 1)          # output pixels per tile side
        rows = max(1, min(step, STRIP_PIXELS // width))
        for top in range(0, height, rows):
            th = min(rows, height - top)
            y0 = height - top - th             # GL rows run bottom-up
            rgb = np.empty((th, width, 3), dtype=np.float32)
            tested = np.empty((th, width), dtype=np.float32)
            for x0 in range(0, width, step):
                tw = min(step, width - x0)
                block = self.read(passes, x0 * n, y0 * n, tw * n, th * n)
                block = block.reshape(th, n, tw, n, 4).mean(axis=(1, 3))[::-1]
                rgb[:, x0:x0 + tw] = block[..., :3]
                tested[:, x0:x0 + tw] = block[..., 3]
            yield top, rgb, tested

    def read(self, passes, x0, y0, width, height):
        """The pixels of the rectangle from (x0, y0), width x height, drawn by
        the passes of a frame tile by tile: (height, width, 4) float32, rows
        bottom-up."""
        out = np.empty((height, width, 4), dtype=np.float32)
        for ty in range(0, height, self.tile):
            for tx in range(0, width, self.tile):
                tw, th = min(self.tile, width - tx), min(self.tile, height - ty)
                target = self._target_for(tw, th)
                passes.draw(target, x0 + tx, y0 + ty, tw, th)
                out[ty:ty + th, tx:tx + tw] = np.frombuffer(
                    target.fbo.read((0, 0, tw, th), components=4, dtype="f4"), dtype=np.float32).reshape(th, tw, 4)
        return out

    def _target_for(self, width, height):
        """The target, at least width x height: one for all tiles, a pass draws
        and reads its lower-left corner."""
        t = self._target
        if t is None or t.width < width or t.height < height:
            if t is not None:
                width, height = max(width, t.width), max(height, t.height)
                self.release()
            self._target = Target(self.ctx, (width, height))
        return self._target

    def release(self):
        if self._target is not None:
            self._target.release()
            self._target = None
