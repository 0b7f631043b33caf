"""What the window and the page show over the frame, and the statistics of
the frames they showed, alike."""

import numpy as np

HEAT_MAX = 16.0          # segments tested at the top of the heat map's scale


def frame_stats(log):
    """Statistics of a flight's frames from (ms, scale) per frame shown."""
    if not log:
        return {"frames": 0, "fps": 0.0, "ms_p50": 0.0, "ms_p95": 0.0, "scale_mean": 0.0}
    ms = np.array([m for m, _ in log])
    return {"frames": len(log), "fps": float(len(log) / (ms.sum() / 1000.0)), "ms_p50": float(np.percentile(ms, 50)),
            "ms_p95": float(np.percentile(ms, 95)), "scale_mean": float(np.mean([s for _, s in log]))}
