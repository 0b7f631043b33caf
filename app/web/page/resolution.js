// Dynamic resolution (app/flight/resolution.py): the traced scale of the
// next frame from the last frame's time, full resolution at rest.
import { clamp } from "./maths.js";

export class Resolution {
  constructor(k) { this.k = k; this.scale = 1; this.wanted = 1; }
  next(frameMs, scaleDrawn, moving) {
    const k = this.k;
    if (!moving) { this.wanted = Math.max(this.wanted, k.min_scale); this.scale = 1; return 1; }
    const budget = k.headroom * 1000 / k.target_fps;
    if (frameMs > 0) this.wanted += k.smoothing * (scaleDrawn * Math.sqrt(budget / frameMs) - this.wanted);
    this.wanted = clamp(this.wanted, k.min_scale, 1);
    this.scale = clamp(Math.floor(this.wanted / k.step) * k.step, k.min_scale, 1);
    return this.scale;
  }
}

// window/viewer.py frame_stats: frames, fps and frame-time percentiles of [ms, scale] pairs.
export function frameStats(log) {
  if (!log.length) return { frames: 0, fps: 0, ms_p50: 0, ms_p95: 0, scale_mean: 0 };
  const ms = log.map(([m]) => m).sort((a, b) => a - b);
  // numpy's default percentile: linear between the closest ranks
  const pct = (q) => {
    const r = (ms.length - 1) * q / 100, lo = Math.floor(r);
    return ms[lo] + (ms[Math.min(lo + 1, ms.length - 1)] - ms[lo]) * (r - lo);
  };
  return { frames: log.length, fps: log.length / (ms.reduce((a, b) => a + b, 0) / 1000), ms_p50: pct(50),
           ms_p95: pct(95), scale_mean: log.reduce((a, [, s]) => a + s, 0) / log.length };
}
