// The camera in flight (app/flight/controls.py) and flight paths
// (app/flight/flightpath.py): the same steps on the same constants, the
// manifest's; tests/test_web.py holds them equal to the Python.
import { PATH_FORMAT } from "./contract.js";
import { add, clamp, degrees, dot, isVector, radians, scale3, sub } from "./maths.js";
import { fetchOk, siteFile } from "./files.js";
import { PageError, state } from "./state.js";

export function flightFrom(cam, speed = 1) {
  const d = sub(cam.look_at, cam.eye), k = state.manifest.flight;
  const pitch = degrees(Math.atan2(d[2], Math.hypot(d[0], d[1])));
  return { position: [...cam.eye], heading: degrees(Math.atan2(d[1], d[0])),
           pitch: clamp(pitch, -k.max_pitch, k.max_pitch), speed, fov: cam.fov };
}

function flightDirection(f) {
  const h = radians(f.heading), p = radians(f.pitch);
  return [Math.cos(p) * Math.cos(h), Math.cos(p) * Math.sin(h), Math.sin(p)];
}

export function flightCamera(f) {
  return { eye: [...f.position], look_at: add(f.position, scale3(flightDirection(f), 10)), up: [0, 0, 1], fov: f.fov };
}

// Flight.step: the flight dt seconds on under inputs inp.
export function flightStep(f, dt, inp) {
  const k = state.manifest.flight;
  const heading = ((f.heading - inp.look_dx * k.mouse_degrees) % 360 + 360) % 360;
  const pitch = clamp(f.pitch - inp.look_dy * k.mouse_degrees, -k.max_pitch, k.max_pitch);
  const moved = { ...f, heading, pitch, speed: f.speed * Math.pow(k.scroll_step, inp.scroll) };
  const h = radians(heading);
  let velocity = add(add(scale3(flightDirection(moved), inp.forward), scale3([Math.sin(h), -Math.cos(h), 0], inp.right)),
                     [0, 0, inp.up]);
  const norm = Math.sqrt(dot(velocity, velocity));
  if (norm > 1) velocity = scale3(velocity, 1 / norm);
  const speed = moved.speed * Math.max(f.position[2], 1) * (inp.fast ? k.fast : 1);
  const pos = add(f.position, scale3(velocity, speed * dt));
  pos[2] = clamp(pos[2], k.min_height, k.max_height);
  return { ...moved, position: pos };
}

// A flight path's flight t seconds after its first sample (FlightPath.at:
// linear between samples, heading the short way round).
export function pathAt(samples, t) {
  const n = samples.length;
  t = clamp(samples[0].t + t, samples[0].t, samples[n - 1].t);
  let lo = 0, hi = n;             // the last sample at or before t, by bisection
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (samples[mid].t <= t) lo = mid; else hi = mid; }
  const k = Math.max(0, Math.min(lo, n - 2));
  const a = samples[k], b = samples[Math.min(k + 1, samples.length - 1)];
  const f = b.t === a.t ? 0 : (t - a.t) / (b.t - a.t);
  const turn = ((b.heading - a.heading + 180) % 360 + 360) % 360 - 180;
  return { position: a.eye.map((p, i) => p + (b.eye[i] - p) * f), heading: ((a.heading + turn * f) % 360 + 360) % 360,
           pitch: a.pitch + (b.pitch - a.pitch) * f, speed: 1,
           fov: a.fov + (b.fov - a.fov) * f };   // (checkSample sets every fov)
}

// FlightPath.load: a sample checked as the desktop checks it.
function checkSample(s, where, last) {
  const lim = state.manifest.limits, number = (v, lo, hi) => Number.isFinite(v) && v >= lo && v <= hi;
  if (!s || typeof s !== "object" || !["t", "eye", "heading", "pitch"].every((k) => k in s)) {
    throw new PageError(`${where}: needs t, eye [x, y, z], heading, pitch`);
  }
  const fov = s.fov === undefined ? lim.default_fov : s.fov;
  if (!number(s.t, -lim.time, lim.time) || !isVector(s.eye) || !s.eye.every((c) => Math.abs(c) <= lim.coordinate)
      || !number(s.heading, -lim.heading, lim.heading) || !number(s.pitch, -lim.pitch, lim.pitch)
      || !number(fov, lim.fov[0], lim.fov[1])) {
    throw new PageError(`${where}: t, eye, heading, pitch and fov must be numbers within the desktop's limits`);
  }
  if (s.t < last) throw new PageError(`${where}: times must not decrease`);
  if (!(s.eye[2] > 0)) throw new PageError(`${where}: the eye must be above the plane`);
  return { t: s.t, eye: [...s.eye], heading: s.heading, pitch: s.pitch, fov };
}

export function checkSamples(samples, name) {
  let last = -Infinity;
  return samples.map((s, i) => { const out = checkSample(s, `${name}: sample ${i}`, last); last = out.t; return out; });
}

// A flight path of this site (replay=FILE, PATH_FORMAT), checked.
export async function loadPath(name) {
  const text = await (await fetchOk(siteFile(name))).text();
  let doc;
  try { doc = JSON.parse(text); } catch (e) { throw new PageError(`${name}: not valid JSON (${e.message})`); }
  const samples = doc && doc.samples;
  if (!doc || doc.format !== PATH_FORMAT || !Array.isArray(samples) || !samples.length) {
    throw new PageError(`${name}: not a flight path (format ${PATH_FORMAT} with samples of t, eye, heading, pitch)`);
  }
  return checkSamples(samples, name);
}
