"""Dynamic resolution: the linear scale at which the window traces while the
camera moves, chosen from measured frame times to hold a frame rate, and
full resolution once the camera comes to rest.

The trace's cost is close to proportional to the pixels traced (scale^2), so
the scale that meets the frame budget is the current one times
sqrt(budget / measured); it moves there smoothly, in steps of STEP (the
scales a frame is drawn at), never below MIN_SCALE.  Everything is a pure
function of the measurements passed in, so tests drive it without a window.
"""

import math
from dataclasses import dataclass

TARGET_FPS = 30.0
MIN_SCALE = 0.25
# The web page's floor: a browser on software WebGL (SwiftShader) traces
# about twenty times slower than llvmpipe, and at MIN_SCALE still draws
# under 20 frames a second (docs/web.md).
WEB_MIN_SCALE = 0.125
STEP = 1 / 16            # scales are multiples of this
HEADROOM = 0.9           # aim this far under the budget (frame times jitter)
SMOOTHING = 0.5          # share of the way to the new scale taken each frame


@dataclass
class Resolution:
    target_fps: float = TARGET_FPS
    scale: float = 1.0           # the scale of the next frame
    _wanted: float = 1.0         # the unquantised estimate

    def next(self, frame_ms, scale_drawn, moving):
        """The scale of the next frame, given the last frame's time, the scale
        it was drawn at, and whether the camera moves.  At rest: 1 (the full
        picture, drawn at once)."""
        if not moving:
            self._wanted = max(self._wanted, MIN_SCALE)
            self.scale = 1.0
            return self.scale
        budget = HEADROOM * 1000.0 / self.target_fps
        if frame_ms > 0:
            ideal = scale_drawn * math.sqrt(budget / frame_ms)
            self._wanted += SMOOTHING * (ideal - self._wanted)
        self._wanted = min(1.0, max(MIN_SCALE, self._wanted))
        self.scale = max(MIN_SCALE, min(1.0, math.floor(self._wanted / STEP) * STEP))
        return self.scale


def traced_size(size, scale):
    """Pixels traced for a window of `size` at a linear scale (at least 1 x 1)."""
    return tuple(max(1, round(v * scale)) for v in size)
