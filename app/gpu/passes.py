"""The frame in passes, so that a pixel pays only for what it shows.

On a SIMD software rasterizer (llvmpipe) every pixel of a block runs all the
straight-line code and the first iteration of every loop, whatever its list
holds; only a block that fails an early depth test, or lies outside the
scissor, skips the shader.  So a frame is drawn in rectangles
(aerotrace.gpu.visibility.Plan): where no pixel has any ground, a clear to the
sky's colour; where no pixel can be traced, the *ground pass* (sky, ground
and its surface, the far field: GROUND_PASS); elsewhere a *base pass* that draws
the same and writes a depth that says which trace a pixel needs: the one
with or without the code of dashes and caps (contract.trace_depth), or none (BASE_PASS);
each with or without the far field's taps; or, where one area covers the
pixel's cell whole and nothing else is listed there, the cover pass's
(COVER_PASS), which lays that fill without walking a list.  Each of these
later passes is drawn over the box of the base pass's squares that may
meet its class (the blocks' classes, visibility.Occupancy) at its depth
with the depth test EQUAL, so blocks with none of its pixels never run it;
it reads the base pass's ground colour and weight and adds what the lines
change, blended additively (TRACE_PASS and COVER_PASS).  A pixel whose
traced colour takes the correction along its footprint's long side goes to
its pass's *corrected* variant instead (contract.ALONG_DEPTH beyond its
class's depth, over the rectangles with the far field's taps), which reads
that correction too (shaders/handoff.glsl): the others pay for no more than
the ground.

The grid view, the brute-force baseline and the far field's bake run as
one pass (SINGLE_PASS), and so does a draw into a plain framebuffer.
"""

import moderngl

from aerotrace.gpu import visibility
from aerotrace.contract import BASE_PASS, GROUND_PASS, HANDOFF_TEXTURES, HANDOFF_UNITS, TRACE_CLASSES, later_passes


class Target:
    """What a frame is drawn into, width x height: the picture (RGBA32F,
    linear RGB and the segments tested in alpha), what the base pass leaves
    the trace passes (``handoff``, contract.HANDOFF_TEXTURES: the ground
    under the lines, RGBA32F, and the correction along the footprint's long
    side, RGBA32UI: shaders/handoff.glsl), and the depth that routes pixels to them.  The
    base pass draws into ``base`` (the ground under the lines alone) or,
    where the far field's taps may correct a traced colour, into
    ``base_corrected`` (the correction too): the bytes a pixel writes cost a
    software rasterizer as much as its shading."""

    def __init__(self, ctx, size):
        self.ctx, self.size = ctx, tuple(int(v) for v in size)
        self.picture = ctx.texture(self.size, 4, dtype="f4")
        self.handoff = [ctx.texture(self.size, 4, dtype=dtype) for _, dtype in HANDOFF_TEXTURES.values()]
        for tex in (self.picture, *self.handoff):
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.depth = ctx.depth_renderbuffer(self.size)
        self.base = ctx.framebuffer(color_attachments=[self.picture, self.handoff[0]], depth_attachment=self.depth)
        self.base_corrected = ctx.framebuffer(color_attachments=[self.picture, *self.handoff],
                                              depth_attachment=self.depth)
        self.fbo = ctx.framebuffer(color_attachments=[self.picture], depth_attachment=self.depth)

    @property
    def width(self):
        return self.size[0]

    @property
    def height(self):
        return self.size[1]

    def release(self):
        for obj in (self.base, self.base_corrected, self.fbo, self.picture, *self.handoff, self.depth):
            obj.release()


class Passes:
    """The variants that draw one frame: a single pass over the whole image,
    or rectangles of it (visibility.Plan) each cleared to the sky's colour
    (variant None), or drawn by the ground pass or the base pass (rects:
    (variant, x0, y0, x1, y1, base, corrected: with the far field's taps)),
    and the later passes, each (variant, depth, box): drawn over its box
    (x0, y0, x1, y1), within trace_box, the box of the base pass's
    rectangles (where the depth is cleared first)."""

    def __init__(self, ctx, single=None, rects=(), trace_box=None, later=(), sky=(0.0, 0.0, 0.0)):
        self.ctx, self.single, self.rects, self.later, self.sky = ctx, single, list(rects), list(later), sky
        self.trace_box = trace_box
        self.post = None      # drawn over each block after the passes: fbo, x0, y0, width, height
        for variant, *_ in self.later:
            for name, unit in HANDOFF_UNITS.items():
                variant.set(name, unit)

    @property
    def variants(self):
        return list({id(v): v for v in [self.single] + [v for v, *_ in self.rects] + [v for v, *_ in self.later]
                     if v is not None}.values())

    def set_uniforms(self, uniforms):
        """The same uniforms (a camera's, once computed) on every variant."""
        for variant in self.variants:
            variant.set_all(uniforms)

    def draw(self, target, x0, y0, width, height):
        """The block of width x height pixels whose lower-left pixel is (x0, y0)
        of the image, into the lower-left corner of a Target (or, without
        trace passes, of any framebuffer).  GL state is left as found: depth
        test, blending and scissors off."""
        plain = not isinstance(target, Target)
        if self.single is not None:
            self.single.draw(target if plain else target.fbo, x0, y0, width, height)
        else:
            self._draw_planned(target, plain, x0, y0, width, height)
        if self.post is not None:        # dusk and night (gpu/night.py), over the whole block
            self.post(target if plain else target.fbo, x0, y0, width, height)

    def _draw_planned(self, target, plain, x0, y0, width, height):
        ctx = self.ctx
        box = lambda r: _within((r[0] - x0, r[1] - y0, r[2] - x0, r[3] - y0), width, height)
        traced = None if self.trace_box is None else box(self.trace_box)
        if traced is not None:       # depth 1 (no trace) wherever the base pass does not write it
            target.fbo.color_mask = (False,) * 4
            target.fbo.clear(depth=1.0, viewport=_viewport(traced))
            target.fbo.color_mask = (True,) * 4
        fbo = target if plain else target.fbo
        for variant, *rect, base, corrected in self.rects:
            rect = box(rect)
            if rect is None:
                continue
            if variant is None:
                fbo.depth_mask = False
                fbo.clear(*self.sky, 0.0, viewport=_viewport(rect))
                fbo.depth_mask = True
            elif base:
                ctx.enable(moderngl.DEPTH_TEST)
                ctx.depth_func = "1"                 # the base pass writes every pixel's depth
                _scissored(variant, target.base_corrected if corrected else target.base, rect, x0, y0, width, height)
                ctx.disable(moderngl.DEPTH_TEST)
            else:
                _scissored(variant, fbo, rect, x0, y0, width, height)
        if traced is None:
            return
        for tex, unit in zip(target.handoff, HANDOFF_UNITS.values()):
            tex.use(unit)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "=="
        target.fbo.depth_mask = False
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        for variant, depth, rect in self.later:
            rect = box(rect)
            if rect is not None:
                variant.set("pass_depth", depth)
                _scissored(variant, target.fbo, rect, x0, y0, width, height)
        ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST)
        target.fbo.depth_mask = True


def planned(ctx, plan, get, layout, sky):
    """A frame's Passes from its visibility.Plan, the variants from get(**selection)
    (Tracer.frame): its rectangles of sky, ground and base pass, then each
    later pass over the box of the base squares that meet its class (no
    occupancy: the trace box)."""
    passes_of = {visibility.GROUND: GROUND_PASS, visibility.BASE: BASE_PASS}
    rects = [(None if r.kind == visibility.SKY
              else get(far_field=layout, frame_pass=passes_of[r.kind], taps=r.far, tier=r.tier, floor=r.floor),
              r.x0, r.y0, r.x1, r.y1, r.kind == visibility.BASE, r.far) for r in plan.rects]
    boxes = plan.layers if plan.layers is not None else (plan.trace_box,) * (len(TRACE_CLASSES) + 1)
    later = []
    for fix in (False, True):       # the corrected variants over the rectangles with taps only
        for (frame_pass, selection, depth), box in zip(later_passes(fix), boxes):
            box = _overlap(box, plan.corrected_box) if fix else box
            if box is not None and plan.trace_box is not None:      # compiled only where drawn
                later.append((get(frame_pass=frame_pass, **selection), depth, box))
    return Passes(ctx, rects=rects, trace_box=plan.trace_box, later=later, sky=sky)


def _overlap(a, b):
    """The overlap of two boxes (x0, y0, x1, y1): None where either is None or they do not overlap."""
    if a is None or b is None:
        return None
    x0, y0, x1, y1 = max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3])
    return (x0, y0, x1, y1) if x0 < x1 and y0 < y1 else None


def _within(rect, width, height):
    """(x0, y0, x1, y1) cut to a width x height block, or None if nothing is left."""
    return _overlap(rect, (0, 0, width, height))


def _viewport(rect):
    return rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1]


def _scissored(variant, fbo, rect, x0, y0, width, height):
    """A pass over one rectangle (x0, y0, x1, y1) of the block only."""
    fbo.scissor = None if rect == (0, 0, width, height) else _viewport(rect)
    variant.draw(fbo, x0, y0, width, height)
    fbo.scissor = None
