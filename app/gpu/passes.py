"""The frame in passes, so that a pixel pays only for what it shows.

On a SIMD software rasterizer (llvmpipe) every pixel of a block runs all the
straight-line code and the first iteration of every loop, whatever its list
holds; only a block that fails an early depth test skips the shader.  So a
frame is a *base pass* that draws what needs no list (sky, ground and its
surface, the far field) and writes a depth that says which trace a pixel
needs: the one with or without the code of dashes and caps (trace_depth), or
none.  Each trace pass
is drawn at its depth with the depth test EQUAL, so blocks with none of its
pixels never run it; it reads the base pass's ground colour and weight and
adds what the lines change, blended additively (shaders/trace.frag, PASS 1
and 2).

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
    """The variants that draw one frame: a single pass, or a base pass and
    the later passes, each (variant, depth)."""

    def __init__(self, ctx, single=None, base=None, later=()):
        self.ctx, self.single, self.base, self.later = ctx, single, base, list(later)
        for variant, depth in self.later:
            variant.set("base_under", UNDER_UNIT)

    @property
    def variants(self):
        return [v for v in (self.single, self.base) if v is not None] + [v for v, _ in self.later]

    def set_uniforms(self, uniforms):
        """The same uniforms (a camera's, once computed) on every variant."""
        for variant in self.variants:
            variant.set_all(uniforms)

    def draw(self, target, x0, y0, width, height):
        """The block of width x height pixels whose lower-left pixel is (x0, y0)
        of the image, into the lower-left corner of a Target (or, in one
        pass, of any framebuffer).  GL state is left as found: depth test and
        blending off."""
        if self.single is not None:
            self.single.draw(target.fbo if isinstance(target, Target) else target, x0, y0, width, height)
            return
        ctx = self.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "1"                     # the base pass writes every pixel's depth
        self.base.draw(target.base, x0, y0, width, height)
        target.under.use(UNDER_UNIT)
        ctx.depth_func = "=="
        target.fbo.depth_mask = False
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        for variant, depth in self.later:
            variant.set("pass_depth", depth)
            variant.draw(target.fbo, x0, y0, width, height)
        ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST)
        target.fbo.depth_mask = True
