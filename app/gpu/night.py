"""The lights at dusk and night on the GPU.

The trace draws the ground under the condition's ambient light and
visibility itself (shaders/pixel.glsl finish, the trace passes).  After a
frame's passes each light is one point, the square of pixels its image
covers, blended additively (shaders/lights.vert, lights.frag, following
aerotrace.scene.lights).  The rasterizer runs the light's fragment shader
over its square only, so a frame pays for the pixels its lights cover, not
for the lights a pixel might see; one vertex a light (not an instance, nor a
quad of four) and a uniform for the rays' determinant keep the per-light work
small.

Per-light attributes, one vertex each, float32 (LAYOUT): position (x, y
from the grid's origin, height, intensity), colour, back, below (linear
RGB), beam (axis x, y, direction code, elevation), spread (half spreads h,
v, glide-slope angle, band; radians), upper (the colour over a second
glide-slope angle, and that angle; < 0: none), flash (period, on, phase).
"""

import math

import moderngl
import numpy as np

from aerotrace.contract import LIGHTS_FRAG, LIGHTS_VERT, MAX_SAMPLES
from aerotrace.gpu.programs import shader_source
from aerotrace.scene import lights as light_model

LAYOUT = ("4f 3f 3f 3f 4f 4f 4f 3f", "position", "colour", "back", "below", "beam", "spread", "upper", "flash")


def model_defines():
    """The light model's constants, as lights.vert's #defines."""
    names = ("NEAR", "FIXTURE_RADIUS", "MIN_SIGMA", "MAX_SIGMA", "SUPPORT", "FAINTEST")
    return {name: repr(float(getattr(light_model, name))) for name in names}


NARROW = 4             # a window of at most this many pixels a side is the narrow variant's (lights.vert)


def vertex_defines(wide):
    """lights.vert's #defines for a variant: the model's constants, the
    variant and the most rows of a window it draws."""
    rows = NARROW if not wide else 2 * math.ceil(light_model.radius(light_model.MAX_SIGMA * MAX_SAMPLES)) + 2
    return {**model_defines(), "WIDE": int(wide), "ROWS": rows, "NARROW": f"{float(NARROW)!r}"}


def attributes(lights, origin):
    """The per-light vertex data of a LightTable, (n, 28) float32."""
    return np.column_stack([
        lights.position[:, :2] - origin, lights.position[:, 2], lights.intensity,
        lights.colour, lights.back, lights.below,
        lights.axis, lights.direction, lights.elevation,
        lights.spread, lights.glide[:, :2], lights.above, lights.glide[:, 2],
        lights.flash]).astype(np.float32)


class Night:
    """One scene's lights on one context, and the two programs."""

    def __init__(self, ctx, lights, origin):
        self.ctx, self.count, self.origin = ctx, len(lights), np.asarray(origin, float)
        self.programs = [ctx.program(vertex_shader=shader_source(LIGHTS_VERT, vertex_defines(wide)),
                                     fragment_shader=shader_source(LIGHTS_FRAG, {"WIDE": wide})) for wide in (0, 1)]
        # Each program's uniforms, looked up once (as programs.Variant does: `name in program` walks them all).
        self._uniforms = [{name: program[name] for name in program if isinstance(program[name], moderngl.Uniform)}
                          for program in self.programs]
        self.vbo = ctx.buffer(attributes(lights, self.origin).tobytes()) if self.count else None
        self.vaos = [ctx.vertex_array(program, [(self.vbo, *LAYOUT)]) for program in self.programs] if self.count else []

    def _set(self, uniforms):
        """Uniforms on both programs, those each has (a compiler drops the unused)."""
        for found in self._uniforms:
            for name, value in uniforms.items():
                if name in found:
                    found[name].value = value

    def prepared(self, camera, width, height, samples, light):
        """The frame's uniforms set for ``draw``: a camera's image of width x
        height samples, `samples` to a pixel's side, at daylight.Conditions light."""
        dir00, ddx, ddy = (np.asarray(v, float) for v in camera.rays(width, height))
        eye = np.asarray(camera.eye, float)
        basis = np.column_stack([ddx, ddy, dir00])
        self._lit, self._guard_px = light.lit and self.count > 0, self._guard(samples)
        self._set({"dir00": tuple(dir00), "ddx": tuple(ddx), "ddy": tuple(ddy), "extinction": light.extinction,
                   "eye": (*(eye[:2] - self.origin), eye[2]), "guard": float(self._guard_px),
                   "det_rays": abs(float(np.linalg.det(basis))), "to_pixel": tuple(np.linalg.inv(basis).T.ravel()),
                   "samples": float(samples), "time": float(light.time), "exposure": light_model.EXPOSURE,
                   "white": light.white})

    def draw(self, fbo, x0, y0, width, height):
        """The lights over a width x height block whose lower-left pixel is (x0, y0) of the image."""
        if self._lit:
            self.draw_lights(fbo, x0, y0, width, height)

    def draw_lights(self, fbo, x0, y0, width, height, only=-1, counting=False):
        """The lights' images alone, added to a block: every light, or the
        one of index `only`; counting, each light's weights in alpha (they
        sum to 1 a light wholly in the picture) instead of its colour."""
        ctx, guard = self.ctx, self._guard_px
        fbo.use()
        ctx.viewport = (-guard, -guard, width + 2 * guard, height + 2 * guard)
        ctx.enable(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        self._set({"tile_origin": (float(x0), float(y0)), "block": (float(width), float(height)),
                   "counting": bool(counting)})
        # One vertex a light, not an instance: a software rasterizer shades vertices in wide batches, and
        # instances one by one.
        for vao in self.vaos:
            vao.render(moderngl.POINTS, vertices=self.count if only < 0 else 1, first=max(only, 0))
        ctx.disable(moderngl.BLEND | moderngl.PROGRAM_POINT_SIZE)
        ctx.viewport = (0, 0, width, height)

    @staticmethod
    def _guard(samples):
        """Pixels of viewport beyond a block: the widest image's half side and a pixel."""
        return int(math.ceil(light_model.radius(light_model.MAX_SIGMA * samples))) + 2

    def release(self):
        for obj in [*self.vaos, *self.programs, self.vbo]:
            if obj is not None:
                obj.release()

