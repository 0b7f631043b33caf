"""The viewer's on-screen display: lines of text drawn by Pillow into a
texture and laid over the frame in the window's top-left corner."""

import moderngl
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from aerotrace.gpu import shader_source
from aerotrace.contract import OVERLAY_FRAG, OVERLAY_VERT

PADDING = 6


class TextOverlay:
    def __init__(self, ctx, scale=1.0):
        self.ctx = ctx
        self.font = ImageFont.load_default(size=max(10, round(14 * scale)))
        self.program = ctx.program(vertex_shader=shader_source(OVERLAY_VERT),
                                   fragment_shader=shader_source(OVERLAY_FRAG))
        self.vao = ctx.vertex_array(self.program, [])
        self.texture = None
        self.lines = None

    def set_lines(self, lines):
        """Re-draw the text image when the text changes."""
        if lines == self.lines:
            return
        self.lines = list(lines)
        text = "\n".join(lines)
        probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
        left, top, right, bottom = probe.multiline_textbbox((0, 0), text, font=self.font, spacing=3)
        size = (right + 2 * PADDING, bottom + 2 * PADDING)
        img = Image.new("RGBA", size, (0, 0, 0, 150))
        ImageDraw.Draw(img).multiline_text((PADDING, PADDING), text, font=self.font, fill=(255, 255, 255, 255),
                                           spacing=3)
        rgba = np.asarray(img, dtype=np.float32) / 255.0
        rgba[..., :3] *= rgba[..., 3:]                 # premultiplied alpha
        data = np.ascontiguousarray((rgba * 255).round().astype(np.uint8))
        if self.texture is None or self.texture.size != size:
            if self.texture is not None:
                self.texture.release()
            self.texture = self.ctx.texture(size, 4)
            self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.texture.write(data.tobytes())

    def draw(self, screen_size, origin=(8, 8)):
        if self.texture is None:
            return
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
        self.texture.use(0)
        self.program["text"].value = 0
        self.program["screen"].value = tuple(float(v) for v in screen_size)
        self.program["rect"].value = (float(origin[0]), float(origin[1]), *map(float, self.texture.size))
        self.vao.render(moderngl.TRIANGLE_STRIP, vertices=4)
        self.ctx.disable(moderngl.BLEND)
