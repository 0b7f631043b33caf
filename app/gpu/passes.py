"""The frame in passes, so that a pixel pays only for what it shows.

On a SIMD software rasterizer (llvmpipe) every pixel of a block runs all the
straight-line code and the first iteration of every loop, whatever its list
holds; only a block that fails an early depth test, or lies outside the
scissor, skips the shader.  So a frame is drawn in bands of rows
(aerotrace.visibility.Plan): rows where no pixel can be traced by the
*ground pass* (sky, ground and its surface, the far field: PASS 3), the
others by a *base pass* that draws the same and writes a depth that says
which trace a pixel needs: the one with or without the code of dashes and
caps (trace_depth), or none (PASS 1); each band with or without the far
field's taps.  Each trace pass is drawn over the base pass's rows at its
depth with the depth test EQUAL, so blocks with none of its pixels never run
it; it reads the base pass's ground colour and weight and adds what the
lines change, blended additively (PASS 2).

The grid view, the brute-force baseline and the far field's bake run as
one pass (PASS 0), and so does a draw into a plain framebuffer.
"""

import moderngl

# Window depths the base pass writes, each a trace pass's (fullscreen.vert's
# pass_depth): TRACE_DEPTH where the cell lists something, twice that where it
# lists a dashed or capped line (packing.STYLED_SHIFT); exact in float and
# alike in both paths.
TRACE_DEPTH = 1 / 16


def trace_depth(styled):
    return TRACE_DEPTH * (1 + int(styled))


UNDER_UNIT = 7             # texture unit of the base pass's ground colour, after the scene's and the far field's


class Target:
    """What a frame is drawn into, width x height: the picture (RGBA32F,
    linear RGB and the segments tested in alpha), the ground under the lines
    that the base pass leaves for the trace pass, and the depth that routes
    pixels to it."""

    def __init__(self, ctx, size):
        self.ctx, self.size = ctx, tuple(int(v) for v in size)
        self.picture = ctx.texture(self.size, 4, dtype="f4")
        self.under = ctx.texture(self.size, 4, dtype="f4")
        for tex in (self.picture, self.under):
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.depth = ctx.depth_renderbuffer(self.size)
        self.base = ctx.framebuffer(color_attachments=[self.picture, self.under], depth_attachment=self.depth)
        self.fbo = ctx.framebuffer(color_attachments=[self.picture], depth_attachment=self.depth)

    @property
    def width(self):
        return self.size[0]

    @property
    def height(self):
        return self.size[1]

    def release(self):
        for obj in (self.base, self.fbo, self.picture, self.under, self.depth):
            obj.release()


class Passes:
    """The variants that draw one frame: a single pass over every row, or
    bands of rows each drawn by the ground pass or the base pass
    (visibility.Plan), and the later passes, each (variant, depth), over the
    base pass's rows."""

    def __init__(self, ctx, single=None, bands=(), later=()):
        self.ctx, self.single, self.bands, self.later = ctx, single, list(bands), list(later)
        for variant, depth in self.later:
            variant.set("base_under", UNDER_UNIT)

    @property
    def variants(self):
        return list({id(v): v for v in [self.single] + [v for v, *_ in self.bands] + [v for v, _ in self.later]
                     if v is not None}.values())

    def set_uniforms(self, uniforms):
        """The same uniforms (a camera's, once computed) on every variant."""
        for variant in self.variants:
            variant.set_all(uniforms)

    def draw(self, target, x0, y0, width, height):
        """The block of width x height pixels whose lower-left pixel is (x0, y0)
        of the image, into the lower-left corner of a Target (or, in one
        pass, of any framebuffer).  GL state is left as found: depth test,
        blending and scissors off."""
        if self.single is not None:
            self.single.draw(target.fbo if isinstance(target, Target) else target, x0, y0, width, height)
            return
        ctx = self.ctx
        traced = None
        for variant, first, end, base in self.bands:
            rows = (max(first - y0, 0), min(end - y0, height))
            if rows[0] >= rows[1]:
                continue
            if base:
                traced = rows if traced is None else (traced[0], rows[1])
                ctx.enable(moderngl.DEPTH_TEST)
                ctx.depth_func = "1"                 # the base pass writes every pixel's depth
            fbo = target.base if base else target.fbo if isinstance(target, Target) else target
            self._scissored(variant, fbo, rows, x0, y0, width, height)
            ctx.disable(moderngl.DEPTH_TEST)
        if traced is None:
            return
        target.under.use(UNDER_UNIT)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "=="
        target.fbo.depth_mask = False
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        for variant, depth in self.later:
            variant.set("pass_depth", depth)
            self._scissored(variant, target.fbo, traced, x0, y0, width, height)
        ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST)
        target.fbo.depth_mask = True

    @staticmethod
    def _scissored(variant, fbo, rows, x0, y0, width, height):
        """A pass over rows (first, end) of the block only."""
        fbo.scissor = None if rows == (0, height) else (0, rows[0], width, rows[1] - rows[0])
        variant.draw(fbo, x0, y0, width, height)
        fbo.scissor = None
