"""What the window and the page show over the frame, and the statistics of
the frames they showed, alike."""

import numpy as np

from aerotrace.flight import controls

HEAT_MAX = 16.0          # segments tested at the top of the heat map's scale


def osd_lines(flight, display, stats, scale):
    """The on-screen display's lines: the frame rate and resolution, where
    the camera is and how it flies, the mode and what is shown; the keys'
    help where asked."""
    x, y, z = flight.position
    lines = [f"{stats.fps:5.1f} fps  {stats.frame_ms:6.1f} ms  resolution x{scale:.2f}",
             f"x {x:9.1f}  y {y:9.1f}  height {z:7.1f} m",
             f"heading {(90 - flight.heading) % 360:5.1f}  pitch {flight.pitch:5.1f}  speed x{flight.speed:.2f}",
             f"{display.mode} mode   {stats.tested_mean:.2f} segments tested per pixel"
             + ("   [far field]" if display.far_field and not display.paper else "")
             + ("   [grid]" if display.grid else "") + ("   [heat]" if display.heat else ""),
             "F1 help  F2 hide"]
    return lines + controls.help_lines() if display.help else lines


def frame_stats(log):
    """Statistics of a flight's frames from (ms, scale) per frame shown."""
    if not log:
        return {"frames": 0, "fps": 0.0, "ms_p50": 0.0, "ms_p95": 0.0, "scale_mean": 0.0}
    ms = np.array([m for m, _ in log])
    return {"frames": len(log), "fps": float(len(log) / (ms.sum() / 1000.0)), "ms_p50": float(np.percentile(ms, 50)),
            "ms_p95": float(np.percentile(ms, 95)), "scale_mean": float(np.mean([s for _, s in log]))}
