"""The time of day a picture is drawn at: how much of the day's light the
ground and its markings get, the sky, how bright a light must be to show
as white, and the visibility that dims lights and far ground.

By day the picture is the trace's as ever, lights unlit.  At dusk and at
night the trace's colours (the map's, as in daylight) are scaled by the
ambient light, the sky is the condition's, and the lights are added
(aerotrace.scene.lights).  A visibility V (metres, the meteorological
optical range) attenuates by exp(-3.912 d / V) over a distance d (the
contrast of a black object falls to the 2 % threshold at V: Koschmieder's
law), lights and ground alike, the ground towards the horizon's colour.
"""

from dataclasses import dataclass, replace

import numpy as np

from aerotrace import checks
from aerotrace.errors import UserError

KOSCHMIEDER = 3.912       # -ln(0.02): the extinction over one visibility


@dataclass(frozen=True)
class Conditions:
    name: str
    ambient: float             # the share of the day's light on the ground and markings
    sky: tuple | None          # linear RGB of the sky (None: the map's own)
    white: float               # cd/m^2 that show as full white: the eye's adaptation
    lit: bool                  # the map's lights are on
    visibility: float | None = None     # metres; None: clear air
    time: float = 0.0          # seconds on the flight clock: the lights' flashes

    def transmittance(self, distance):
        """exp(-3.912 d / V): what is left of a light over `distance` metres."""
        return np.exp(-self.extinction * np.asarray(distance, float))

    @property
    def extinction(self):
        """Per metre: 3.912 / V, 0 in clear air."""
        return 0.0 if self.visibility is None else KOSCHMIEDER / self.visibility


DAY = Conditions("day", 1.0, None, 0.0, False)
DUSK = Conditions("dusk", 0.2, (0.045, 0.055, 0.12), 3000.0, True)
NIGHT = Conditions("night", 0.05, (0.002, 0.003, 0.008), 300.0, True)
NAMES = {c.name: c for c in (DAY, DUSK, NIGHT)}
MAX_VISIBILITY = 1.0e6    # metres: clearer air than any on Earth
MAX_TIME = 1.0e6          # seconds on the clock: float32 keeps its flashes to 0.1 s there


def conditions(light="day", visibility=None, time=None):
    """A time of day by name, with a visibility in metres (None: clear)
    and the flight clock's time in seconds (None: the condition's)."""
    if isinstance(light, Conditions):
        chosen = light
    elif light not in NAMES:
        raise UserError(f"the light must be one of {', '.join(NAMES)}, got {light!r}")
    else:
        chosen = NAMES[light]
    if visibility is not None:
        chosen = replace(chosen, visibility=checks.number(visibility, "the visibility", 1.0, MAX_VISIBILITY,
                                                          unit=" metres"))
    if time is not None:
        chosen = replace(chosen, time=checks.number(time, "the time", -MAX_TIME, MAX_TIME, unit=" seconds"))
    return chosen
