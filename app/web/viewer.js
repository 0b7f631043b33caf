// aerotrace in a browser: the desktop viewer's fly-over on WebGL2.
//
// Everything the method needs comes from the exported site (aerotrace
// export-web): shaders/trace.frag is the desktop's trace shader with a GLSL
// ES 3.00 preamble and the scene's #defines; manifest.json lists the
// variants' selection #defines, the scene's uniforms, the packed textures and
// the viewer's keys and constants.  This module only loads them, keeps the
// camera, and draws a frame in the desktop's passes (app/gpu/passes.py):
// a base pass that writes a depth routing each pixel to the trace pass it
// needs, the trace passes drawn with the depth test EQUAL and added
// (additive blend into RGBA32F: EXT_float_blend), or in one pass (the
// default, see start), then the present pass (sRGB) into the canvas.
//
// The URL sets the view: ?eye=x,y,z&look_at=x,y,z&up=x,y,z&fov=deg&mode=
// smooth|paper&far_field=0|1&osd=0, and the page keeps its address so while
// the camera rests (copy it to share the view).  max_texture=N lowers the
// texture limit (to try a map against a smaller GPU's); passes=classed draws
// in the desktop's classed passes; replay=FILE flies a flight path
// (aerotrace-path/1, as view --replay) from the site's folder, once.

const params = new URLSearchParams(location.search);
const canvas = document.getElementById("view");
const osd = document.getElementById("osd");
const tools = document.getElementById("tools");
const messageBox = document.getElementById("message");

// What tests and scripts read: readiness, faults, the camera, frame statistics.
const api = window.aerotrace = { ready: false, error: null, frames: 0, traced: 0, rest: false };

class PageError extends Error {}

function showMessage(text) {
  messageBox.textContent = text;
  messageBox.hidden = false;
  api.error = text;
}

// ------------------------------------------------------------ vectors
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale3 = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const normalise = (a) => scale3(a, 1 / Math.sqrt(dot(a, a)));
const radians = (d) => d * Math.PI / 180;
const degrees = (r) => r * 180 / Math.PI;
const clamp = (x, lo, hi) => Math.max(lo, Math.min(hi, x));

// ------------------------------------------------------------ camera (app/scene/camera.py)
const isVector = (v) => Array.isArray(v) && v.length === 3 && v.every(Number.isFinite);

// Camera.validate: the camera checked, its up vector made a unit one (scaled
// first, so that no square overflows); the limits are the manifest's.
function checkCamera(cam) {
  const lim = manifest.limits;
  if (!isVector(cam.eye) || !isVector(cam.look_at) || !isVector(cam.up) || !Number.isFinite(cam.fov)) {
    throw new PageError("camera: eye, look-at and up must be three finite numbers each, fov a finite number");
  }
  if (![...cam.eye, ...cam.look_at].every((c) => Math.abs(c) <= lim.coordinate)) {
    throw new PageError(`camera: eye and look-at must be within ${lim.coordinate} m of the origin`);
  }
  if (!(cam.eye[2] > 0)) throw new PageError(`camera: the eye must be above the plane z = 0, got z = ${cam.eye[2]}`);
  if (!(cam.fov >= lim.fov[0] && cam.fov <= lim.fov[1])) {
    throw new PageError(`camera: the field of view must be ${lim.fov[0]} to ${lim.fov[1]} degrees, got ${cam.fov}`);
  }
  const f = sub(cam.look_at, cam.eye);
  if (Math.sqrt(dot(f, f)) < lim.min_distance) throw new PageError("camera: the look-at point equals the eye");
  const big = Math.max(...cam.up.map(Math.abs));
  if (big === 0) throw new PageError("camera: the up vector is zero");
  const up = normalise(scale3(cam.up, 1 / big));
  const c = cross(normalise(f), up);
  if (Math.sqrt(dot(c, c)) < 1e-6) throw new PageError("camera: the up vector is parallel to the viewing direction");
  return { ...cam, up };
}

// Unit forward, right and up, as the look-at view matrix has them.
function basis(cam) {
  const forward = normalise(sub(cam.look_at, cam.eye));
  const right = normalise(cross(forward, cam.up));
  return [forward, right, normalise(cross(right, forward))];
}

// The rays of a width x height image (Camera.rays) and the eye relative to
// its cell's corner (programs.camera_uniforms), in doubles like numpy.
function cameraUniforms(cam, width, height) {
  const [forward, right, up] = basis(cam);
  const half = Math.tan(radians(cam.fov) / 2), aspect = width / height;
  const dir00 = sub(sub(forward, scale3(right, half * aspect)), scale3(up, half));
  const size = manifest.uniforms.cell_size, origin = manifest.origin;
  const cell = [0, 1].map((i) => Math.floor((cam.eye[i] - origin[i]) / size));
  const local = [0, 1].map((i) => cam.eye[i] - (origin[i] + cell[i] * size));
  return { eye_cell: cell, eye_local: [local[0], local[1], cam.eye[2]], dir00,
           ddx: scale3(right, 2 * half * aspect / width), ddy: scale3(up, 2 * half / height) };
}

const sameCamera = (a, b) => !!a && !!b && a.fov === b.fov &&
  [0, 1, 2].every((i) => a.eye[i] === b.eye[i] && a.look_at[i] === b.look_at[i] && a.up[i] === b.up[i]);

function cameraFromUrl() {
  if (!params.has("eye") && !params.has("look_at")) return null;
  const vector = (name, fallback) => {
    if (!params.has(name)) {
      if (fallback) return fallback;
      throw new PageError(`the URL gives no ${name}=x,y,z`);
    }
    const v = params.get(name).split(",").map(Number);
    if (v.length !== 3 || !v.every(Number.isFinite)) throw new PageError(`the URL's ${name} must be three numbers x,y,z, got "${params.get(name)}"`);
    return v;
  };
  const fov = params.has("fov") ? Number(params.get("fov")) : manifest.camera.fov;
  return checkCamera({ eye: vector("eye"), look_at: vector("look_at"), up: vector("up", [0, 0, 1]), fov });
}

// ------------------------------------------------------------ flight (app/window/flight.py)
function flightFrom(cam, speed = 1) {
  const d = sub(cam.look_at, cam.eye), k = manifest.flight;
  const pitch = degrees(Math.atan2(d[2], Math.hypot(d[0], d[1])));
  return { position: [...cam.eye], heading: degrees(Math.atan2(d[1], d[0])),
           pitch: clamp(pitch, -k.max_pitch, k.max_pitch), speed, fov: cam.fov };
}

function flightDirection(f) {
  const h = radians(f.heading), p = radians(f.pitch);
  return [Math.cos(p) * Math.cos(h), Math.cos(p) * Math.sin(h), Math.sin(p)];
}

function flightCamera(f) {
  return { eye: [...f.position], look_at: add(f.position, scale3(flightDirection(f), 10)), up: [0, 0, 1], fov: f.fov };
}

function flightStep(f, dt, inp) {
  const k = manifest.flight;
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

// A flight path's flight at time t (FlightPath.at: linear between samples,
// heading the short way round).
function pathAt(samples, t) {
  t = clamp(t, samples[0].t, samples[samples.length - 1].t);
  let k = 0;
  while (k < samples.length - 2 && samples[k + 1].t <= t) ++k;
  const a = samples[k], b = samples[Math.min(k + 1, samples.length - 1)];
  const f = b.t === a.t ? 0 : (t - a.t) / (b.t - a.t);
  const turn = ((b.heading - a.heading + 180) % 360 + 360) % 360 - 180;
  return { position: a.eye.map((p, i) => p + (b.eye[i] - p) * f), heading: ((a.heading + turn * f) % 360 + 360) % 360,
           pitch: a.pitch + (b.pitch - a.pitch) * f, speed: 1, fov: a.fov + (b.fov - a.fov) * f };   // (checkSample sets every fov)
}

// A file of this site by a relative name: nothing of another origin, no
// data: or blob: URL, nothing outside the site's folder.
function siteFile(name) {
  const url = new URL(name, location.href), base = new URL(".", location.href);
  if (url.origin !== location.origin || !/^https?:$/.test(url.protocol) || !url.pathname.startsWith(base.pathname)) {
    throw new PageError(`${name}: replay= takes the name of a file of this site`);
  }
  return url.href;
}

// FlightPath.load: every sample checked as the desktop checks it.
function checkSample(s, where, last) {
  const lim = manifest.limits, number = (v, lo, hi) => Number.isFinite(v) && v >= lo && v <= hi;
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

async function loadPath(name) {
  const doc = await (await fetchOk(siteFile(name))).json();
  const samples = doc && doc.samples;
  if (!doc || doc.format !== "aerotrace-path/1" || !Array.isArray(samples) || !samples.length) {
    throw new PageError(`${name}: not a flight path (format aerotrace-path/1 with samples of t, eye, heading, pitch)`);
  }
  return checkSamples(samples, name);
}

function checkSamples(samples, name) {
  let last = -Infinity;
  return samples.map((s, i) => { const out = checkSample(s, `${name}: sample ${i}`, last); last = out.t; return out; });
}

// ------------------------------------------------------------ dynamic resolution (app/window/resolution.py)
class Resolution {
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

// ------------------------------------------------------------ GL set-up
let gl, manifest, maxTexture, classed, shaders = {};

async function fetchOk(name) {
  const response = await fetch(name);
  if (!response.ok) throw new PageError(`${name}: ${response.status} ${response.statusText} (is this an exported site?)`);
  return response;
}

function compile(type, source, name) {
  const shader = gl.createShader(type);
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
  if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new PageError(`${name}: ${gl.getShaderInfoLog(shader)}`);
  return shader;
}

// A shader's text with #defines after its #version line (programs.shader_source does the same).
const withDefines = (text, defines) => {
  const cut = text.indexOf("\n");
  return text.slice(0, cut + 1) + Object.entries(defines).map(([k, v]) => `#define ${k} ${v}\n`).join("") + text.slice(cut + 1);
};

class Program {
  constructor(fragment, defines, name) {
    this.program = gl.createProgram();
    gl.attachShader(this.program, compile(gl.VERTEX_SHADER, shaders["fullscreen.vert"], "fullscreen.vert"));
    gl.attachShader(this.program, compile(gl.FRAGMENT_SHADER, withDefines(shaders[fragment], defines), name));
    gl.linkProgram(this.program);
    if (!gl.getProgramParameter(this.program, gl.LINK_STATUS)) throw new PageError(`${name}: ${gl.getProgramInfoLog(this.program)}`);
    this.uniforms = {};
    for (let i = 0; i < gl.getProgramParameter(this.program, gl.ACTIVE_UNIFORMS); ++i) {
      const info = gl.getActiveUniform(this.program, i);
      this.uniforms[info.name] = { type: info.type, location: gl.getUniformLocation(this.program, info.name) };
    }
  }
  // Like programs.Variant.set: a uniform the compiler dropped is skipped.
  set(name, value) {
    const u = this.uniforms[name];
    if (!u) return;
    gl.useProgram(this.program);
    const v = Array.isArray(value) ? value : [typeof value === "boolean" ? Number(value) : value];
    switch (u.type) {
      case gl.FLOAT: gl.uniform1f(u.location, v[0]); break;
      case gl.FLOAT_VEC2: gl.uniform2f(u.location, v[0], v[1]); break;
      case gl.FLOAT_VEC3: gl.uniform3f(u.location, v[0], v[1], v[2]); break;
      case gl.FLOAT_VEC4: gl.uniform4f(u.location, v[0], v[1], v[2], v[3]); break;
      case gl.INT_VEC2: gl.uniform2i(u.location, v[0], v[1]); break;
      default: gl.uniform1i(u.location, v[0]);      // int, bool, samplers
    }
  }
  setAll(values) { for (const [k, v] of Object.entries(values)) this.set(k, v); }
  draw(width, height) {
    gl.useProgram(this.program);
    gl.viewport(0, 0, width, height);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
  }
}

// A flat array as a texture of rows at most maxTexture wide (packing.wrap_rows:
// item k at (k % width, k / width)); the width stays a power of two.
function wrapTexture(name, info, buffer) {
  const Array_ = info.type === "u32" ? Uint32Array : Float32Array;
  const data = new Array_(buffer);
  const limit = Math.min(maxTexture, manifest.wrap_width);
  let width = info.width;
  while (width > limit) width >>= 1;
  while (Math.ceil(info.items / width) > maxTexture && width * 2 <= limit) width <<= 1;
  const rows = Math.max(1, Math.ceil(info.items / width));
  if (rows > maxTexture) {
    throw new PageError(`This map is too large for this browser's textures: its ${name} table needs ` +
      `${width} x ${rows} texels and the largest texture here is ${maxTexture} x ${maxTexture}. ` +
      `Export it with larger domains (aerotrace render --cell-size shows the grid), or view it in the desktop viewer.`);
  }
  const padded = new Array_(rows * width * info.components);
  padded.set(data.subarray(0, Math.min(data.length, padded.length)));
  const [internal, format] = info.type === "u32"
    ? (info.components === 1 ? [gl.R32UI, gl.RED_INTEGER] : [gl.RGBA32UI, gl.RGBA_INTEGER])
    : (info.components === 1 ? [gl.R32F, gl.RED] : [gl.RGBA32F, gl.RGBA]);
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texStorage2D(gl.TEXTURE_2D, 1, internal, width, rows);
  gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, width, rows, format, info.type === "u32" ? gl.UNSIGNED_INT : gl.FLOAT, padded);
  sampling();
  return { tex, shift: Math.log2(width) };
}

// A bound texture's filter (both ways) and edge clamping.
function sampling(filter = gl.NEAREST) {
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, filter);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, filter);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
}

// The far-field pyramid (app/gpu/farfield.py): the coarse pyramid's levels
// and the fine levels below them, one RGBA PNG per level (colour premultiplied
// by coverage, sRGB-encoded; coverage linear), rows bottom-up as uploaded.
// The page's fine window spans the whole map, every block resident, where its
// base fits the texture limit; elsewhere the taps read the coarse pyramid
// alone, from its first level that fits (each level is the exact average of
// the one below: the pyramid of a coarser bake).
async function levelsTexture(files, first, w, h) {
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texStorage2D(gl.TEXTURE_2D, files.length - first, gl.SRGB8_ALPHA8, w, h);
  gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
  for (let level = first; level < files.length; ++level) {
    const blob = await (await fetchOk(files[level])).blob();
    const bitmap = await createImageBitmap(blob, { premultiplyAlpha: "none", colorSpaceConversion: "none" });
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texSubImage2D(gl.TEXTURE_2D, level - first, 0, 0, bitmap.width, bitmap.height, gl.RGBA, gl.UNSIGNED_BYTE, bitmap);
    bitmap.close();
  }
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  return tex;
}

function texelTexture(format, type, texel) {
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texImage2D(gl.TEXTURE_2D, 0, format, 1, 1, 0, format === gl.R8 ? gl.RED : gl.RGBA, type, texel);
  sampling();
  return tex;
}

async function farFieldTextures(far) {
  const coarseSize = far.size.map((v) => v >> far.coarse_level);
  let first = 0;
  while (first < far.coarse.length - 1 && Math.max(...coarseSize) >> first > maxTexture) ++first;
  const [w, h] = coarseSize.map((v) => v >> first);
  if (Math.max(w, h) > maxTexture) return null;
  const fine = far.fine.length > 0 && Math.max(...far.size) <= maxTexture;
  const { farfield, farfine, far_resident } = manifest.units;
  farUniforms = { ...far.uniforms, far_coarse: far.uniforms.far_coarse + first, far_fine: fine ? far.uniforms.far_fine : 0,
                  farfield, farfine, far_resident };
  api.farFirstLevel = fine ? 0 : far.coarse_level + first;
  return [await levelsTexture(far.coarse, first, w, h),
          fine ? await levelsTexture(far.fine, 0, ...far.size) : texelTexture(gl.RGBA8, gl.UNSIGNED_BYTE, new Uint8Array(4)),
          texelTexture(gl.R8, gl.UNSIGNED_BYTE, new Uint8Array([fine ? 255 : 0]))];
}

// ------------------------------------------------------------ the frame (app/gpu/passes.py)
let textures, farTextures = null, farUniforms = null, sceneUniforms, programs = {}, present, target = null;

function variant(name) {
  if (!programs[name]) {
    const p = new Program("trace.frag", manifest.variants[name], `trace.frag (${name})`);
    p.setAll(sceneUniforms);
    if (name.endsWith("-far")) p.setAll(farUniforms);
    programs[name] = p;
  }
  return programs[name];
}

class Target {
  constructor(width, height) {
    this.width = width; this.height = height;
    const texture = (filter) => {
      const tex = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, tex);
      gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32F, width, height);
      sampling(filter);
      return tex;
    };
    this.picture = texture(gl.getExtension("OES_texture_float_linear") ? gl.LINEAR : gl.NEAREST);   // upscaled
    this.under = texture(gl.NEAREST);
    this.depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, this.depth);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT32F, width, height);
    const fbo = (colours) => {
      const f = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, f);
      colours.forEach((tex, i) => gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + i, gl.TEXTURE_2D, tex, 0));
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, this.depth);
      gl.drawBuffers(colours.map((_, i) => gl.COLOR_ATTACHMENT0 + i));
      if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) throw new PageError("the frame's float framebuffer is not complete on this browser");
      return f;
    };
    this.base = fbo([this.picture, this.under]);
    this.fbo = fbo([this.picture]);
  }
  release() {
    [this.base, this.fbo].forEach((f) => gl.deleteFramebuffer(f));
    [this.picture, this.under].forEach((t) => gl.deleteTexture(t));
    gl.deleteRenderbuffer(this.depth);
  }
}

function bindTextures(far) {
  manifest.textureOrder.forEach((name, unit) => {
    gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(gl.TEXTURE_2D, textures[name].tex);
  });
  if (far) {
    farTextures.forEach((tex, k) => {
      gl.activeTexture(gl.TEXTURE0 + manifest.units.farfield + k);
      gl.bindTexture(gl.TEXTURE_2D, tex);
    });
  }
}

// One frame of camera cam into the lower-left width x height pixels of the target.
function trace(cam, width, height, d) {
  const mode = d.paper ? "paper" : "smooth";
  const far = d.far_field && !d.paper && farTextures !== null;
  const suffix = far ? "-far" : "";
  const uniforms = { ...cameraUniforms(cam, width, height), tile_origin: [0, 0] };
  bindTextures(far);
  if (d.grid || !classed) {             // one pass (the grid view, and by default)
    const p = variant(`${mode}-${d.grid ? "grid" : "single"}${suffix}`);
    p.setAll(uniforms);
    gl.bindFramebuffer(gl.FRAMEBUFFER, target.fbo);
    p.draw(width, height);
    return;
  }
  const base = variant(`${mode}-base${suffix}`);
  base.setAll(uniforms);
  gl.bindFramebuffer(gl.FRAMEBUFFER, target.base);
  gl.enable(gl.DEPTH_TEST);
  gl.depthFunc(gl.ALWAYS);
  gl.depthMask(true);
  base.draw(width, height);
  gl.activeTexture(gl.TEXTURE0 + manifest.units.base_under);
  gl.bindTexture(gl.TEXTURE_2D, target.under);
  gl.bindFramebuffer(gl.FRAMEBUFFER, target.fbo);
  gl.depthFunc(gl.EQUAL);
  gl.depthMask(false);
  gl.enable(gl.BLEND);
  gl.blendFunc(gl.ONE, gl.ONE);
  for (const [name, depth] of manifest.later_passes) {   // site.later_passes
    const p = variant(`${mode}-${name}`);
    p.setAll({ ...uniforms, base_under: manifest.units.base_under, pass_depth: depth });
    p.draw(width, height);
  }
  gl.disable(gl.BLEND);
  gl.disable(gl.DEPTH_TEST);
  gl.depthMask(true);
}

function presentFrame(traced, d) {
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.activeTexture(gl.TEXTURE0);
  gl.bindTexture(gl.TEXTURE_2D, target.picture);
  present.setAll({ frame: 0, traced, screen: [canvas.width, canvas.height], heat: d.heat, heat_max: manifest.heat_max });
  present.draw(canvas.width, canvas.height);
}

// ------------------------------------------------------------ the viewer (app/window/viewer.py)
const display = { paper: params.get("mode") === "paper", far_field: params.get("far_field") !== "0",
                  grid: false, heat: false, osd: params.get("osd") !== "0", help: false };
let fixed = null;         // a camera shown exactly (the URL's, a viewpoint's) until the user moves
let flight, resolution, drawn = null, previous = null;
// Keys held, each with the time it went down; the time a key was held
// since the last frame counts even if it went up before that frame came.
const held = new Map(), heldBefore = new Map();
let look = [0, 0], scroll = 0, fps = 0, frameMs = 0, testedMean = 0, frameLog = [];

const currentCamera = () => fixed || flightCamera(flight);

const KEY_NAMES = { ShiftLeft: "LEFT_SHIFT", ShiftRight: "RIGHT_SHIFT", Escape: "ESCAPE" };
function keyName(event) {
  if (KEY_NAMES[event.code]) return KEY_NAMES[event.code];
  if (/^Key[A-Z]$/.test(event.code)) return event.code.slice(3);
  if (/^Digit[0-9]$/.test(event.code)) return event.code.slice(5);
  return event.code;       // F1 ... F12
}

const actions = {
  quit: () => document.exitPointerLock(),
  capture: () => (document.pointerLockElement ? document.exitPointerLock()
                                              : Promise.resolve(canvas.requestPointerLock()).catch(() => {})),
  reset: () => { fixed = checkCamera(manifest.camera); },
  view: (k) => { fixed = checkCamera(manifest.views[String(k)]); },
  toggle: (name) => { display[name] = !display[name]; },
  shot: () => screenshot(),
};

// The inputs of the frame interval (last, now], in ms: a movement key
// counts for the part of it that it was held, so a press shorter than a
// frame still moves the camera by as far as it was held.
function inputs(last, now) {
  const axes = { forward: 0, right: 0, up: 0 }, span = Math.max(now - last, 1e-3);
  for (const [key, axis, sign] of manifest.keys.move) {
    const down = held.has(key) ? now - Math.max(held.get(key), last) : 0;
    axes[axis] += sign * clamp(((heldBefore.get(key) || 0) + Math.max(down, 0)) / span, 0, 1);
  }
  heldBefore.clear();
  for (const axis in axes) axes[axis] = clamp(axes[axis], -1, 1);
  const inp = { ...axes, fast: held.has("LEFT_SHIFT") || held.has("RIGHT_SHIFT"),
                look_dx: look[0], look_dy: look[1], scroll };
  look = [0, 0]; scroll = 0;
  return inp;
}

function osdLines(cam) {
  const f = fixed ? flightFrom(fixed, flight.speed) : flight;
  const [x, y, z] = cam.eye;
  const n = (v, w, p = 1) => v.toFixed(p).padStart(w);
  const lines = [
    `${n(fps, 5)} fps  ${n(frameMs, 6)} ms  resolution x${resolution.scale.toFixed(2)}`,
    `x ${n(x, 9)}  y ${n(y, 9)}  height ${n(z, 7)} m`,
    `heading ${n(((90 - f.heading) % 360 + 360) % 360, 5)}  pitch ${n(f.pitch, 5)}  speed x${f.speed.toFixed(2)}`,
    `${display.paper ? "paper" : "smooth"} mode   ${testedMean.toFixed(2)} segments tested per pixel` +
      (display.far_field && !display.paper ? (farTextures ? `   [far field${api.farFirstLevel ? ` from level ${api.farFirstLevel}` : ""}]` : manifest.far_field
        ? "   [far field: too large for this browser's textures]" : "   [far field: none, the grid is too large]") : "") +
      (display.grid ? "   [grid]" : "") + (display.heat ? "   [heat]" : ""),
    `${manifest.name}   F1 help  F2 hide`];
  const page = ["In this page: F12 or the Screenshot button downloads the PNG and its camera JSON;",
                "Esc or C releases the mouse; a click captures it; the address holds the view."];
  return display.help ? lines.concat([`WebGL2 on ${api.renderer}`], manifest.keys.help, page) : lines;
}

function resize() {
  const ratio = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(canvas.clientWidth * ratio)), h = Math.max(1, Math.round(canvas.clientHeight * ratio));
  if (canvas.width !== w || canvas.height !== h || !target) {
    canvas.width = w; canvas.height = h;
    if (target) target.release();
    target = new Target(w, h);
    drawn = null;
  }
}

// Trace the view unless the picture already shows it, then present it.
function draw(scale) {
  resize();
  const cam = currentCamera();
  const traced = [Math.max(1, Math.round(canvas.width * scale)), Math.max(1, Math.round(canvas.height * scale))];
  const shown = JSON.stringify([cam, display.paper, display.grid, display.far_field, traced]);
  if (shown !== drawn) {
    trace(cam, traced[0], traced[1], display);
    drawn = shown;
    api.traced += 1;
  }
  presentFrame(traced, display);
  api.rest = scale === 1 && shown === drawn;
  if (api.rest) keepAddress(cam);
  // For a headless screenshot: the canvas says when it holds the view at full resolution.
  canvas.toggleAttribute("data-full-resolution", api.rest);
  api.tracedSize = traced;
  osd.hidden = !display.osd;
  tools.hidden = !display.osd;        // osd=0: nothing but the picture
  if (display.osd) osd.textContent = osdLines(cam).join("\n");
}

// The view in the address bar, so that a link shows it again.
let address = null;
function keepAddress(cam) {
  const view = new URLSearchParams(params);
  for (const key of ["eye", "look_at", "up"]) view.set(key, cam[key].join(","));
  view.set("fov", String(cam.fov));
  view.set("mode", display.paper ? "paper" : "smooth");
  const text = `?${view.toString().replace(/%2C/g, ",")}`;
  if (text !== address) {
    address = text;
    history.replaceState(null, "", text);
  }
}

// The segments tested per pixel, read back from the picture's alpha now and then.
function readTested() {
  const [w, h] = api.tracedSize;
  const data = new Float32Array(w * h * 4);
  gl.bindFramebuffer(gl.FRAMEBUFFER, target.fbo);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.FLOAT, data);
  let sum = 0;
  for (let i = 3; i < data.length; i += 4) sum += data[i];
  testedMean = sum / (w * h);
}

function frameStats(log) {
  if (!log.length) return { frames: 0, fps: 0, ms_p50: 0, ms_p95: 0, scale_mean: 0 };
  const ms = log.map(([m]) => m).sort((a, b) => a - b);
  // numpy's default percentile: linear between the closest ranks
  const pct = (q) => { const r = (ms.length - 1) * q / 100, lo = Math.floor(r); return ms[lo] + (ms[Math.min(lo + 1, ms.length - 1)] - ms[lo]) * (r - lo); };
  return { frames: log.length, fps: log.length / (ms.reduce((a, b) => a + b, 0) / 1000), ms_p50: pct(50), ms_p95: pct(95),
           scale_mean: log.reduce((a, [, s]) => a + s, 0) / log.length };
}

function download(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

// The view at full resolution as PNG, with its camera (aerotrace render --camera FILE reproduces it).
function screenshot() {
  draw(1);
  const cam = currentCamera();
  const stamp = new Date().toISOString().replace(/[-:]/g, "").replace("T", "-").replace(/\..*/, "");
  const name = `aerotrace-${stamp}`;
  const text = JSON.stringify({ format: manifest.camera_format, eye: cam.eye, look_at: cam.look_at, up: cam.up, fov: cam.fov }, null, 2);
  canvas.toBlob((png) => {
    download(png, `${name}.png`);
    download(new Blob([text + "\n"], { type: "application/json" }), `${name}.json`);
  }, "image/png");
}

function listen() {
  window.addEventListener("keydown", (event) => {
    const name = keyName(event);
    const action = manifest.keys.actions.find(([key]) => key === name);
    if (action && /^F\d+$/.test(name)) event.preventDefault();     // the viewer's F keys, not the browser's
    if (event.repeat) return;
    held.set(name, event.timeStamp);
    if (action) actions[action[1][0]](...action[1].slice(1));
  });
  window.addEventListener("keyup", (event) => {
    const name = keyName(event);
    if (!held.has(name)) return;
    const since = Math.max(held.get(name), lastFrame);
    heldBefore.set(name, (heldBefore.get(name) || 0) + Math.max(event.timeStamp - since, 0));
    held.delete(name);
  });
  window.addEventListener("blur", () => held.clear());
  // Mouse look with the pointer locked (a click locks it), or while a button
  // is held where the browser refuses the lock.
  let dragging = false;
  canvas.addEventListener("mousedown", () => { dragging = true; });
  window.addEventListener("mouseup", () => { dragging = false; });
  canvas.addEventListener("click", () => {
    if (!document.pointerLockElement) Promise.resolve(canvas.requestPointerLock()).catch(() => {});
  });
  document.addEventListener("mousemove", (event) => {
    if (document.pointerLockElement === canvas || dragging) { look[0] += event.movementX; look[1] += event.movementY; }
  });
  canvas.addEventListener("wheel", (event) => { event.preventDefault(); scroll += event.deltaY < 0 ? 1 : -1; }, { passive: false });
  document.getElementById("shot").addEventListener("click", screenshot);
  window.addEventListener("resize", () => { drawn = null; });
}

let lastFrame = performance.now();     // the time of the last frame's inputs (inputs, keyup)

function loop(replay) {
  let last = performance.now(), statsAt = last, frames = 0, replayStart = null;
  lastFrame = last;
  const tick = (now) => {
    const dt = (now - last) / 1000;
    const inp = inputs(last, now);
    last = lastFrame = now;
    let ending = false;
    if (replay && !api.replayDone) {
      // The clock starts with the first frame on screen; the last frame is drawn at rest.
      if (replayStart === null) { replayStart = now; frameLog = []; previous = null; }
      const duration = replay[replay.length - 1].t, t = Math.min((now - replayStart) / 1000, duration);
      ending = t >= duration;
      flight = pathAt(replay, t);
      fixed = null;
    } else if (inp.forward || inp.right || inp.up || inp.look_dx || inp.look_dy) {
      // A shown camera (the URL's, a viewpoint's) stays exact until the user moves or looks.
      if (fixed) { flight = flightFrom(fixed, flight.speed); fixed = null; }
      flight = flightStep(flight, dt, inp);
    } else if (inp.scroll) {
      flight = { ...flight, speed: flight.speed * Math.pow(manifest.flight.scroll_step, inp.scroll) };
    }
    const cam = currentCamera();
    const moving = previous !== null && !sameCamera(cam, previous) && !ending;
    if (previous !== null && !api.replayDone) frameLog.push([1000 * dt, resolution.scale]);
    const scale = params.get("dynamic") === "0" ? 1 : resolution.next(1000 * dt, resolution.scale, moving);
    previous = cam;
    draw(scale);
    if (ending) api.replayDone = true;
    api.frames += 1;
    frames += 1;
    if (now - statsAt >= 500) {
      fps = frames * 1000 / (now - statsAt);
      frameMs = (now - statsAt) / frames;
      readTested();
      frames = 0;
      statsAt = now;
    }
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}

async function start() {
  gl = canvas.getContext("webgl2", { antialias: false, alpha: false, depth: false, preserveDrawingBuffer: true });
  if (!gl) throw new PageError("This browser has no WebGL2; the aerotrace viewer needs it.");
  if (!gl.getExtension("EXT_color_buffer_float")) throw new PageError("This browser's WebGL2 cannot draw into float textures (EXT_color_buffer_float), which the trace needs.");
  // One pass by default: on SwiftShader the classed passes cost about twice
  // as much (its early depth test does not skip the trace passes' blocks);
  // passes=classed draws the desktop's passes (docs/web.md has the figures).
  classed = !!gl.getExtension("EXT_float_blend") && params.get("passes") === "classed";
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  api.renderer = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  maxTexture = gl.getParameter(gl.MAX_TEXTURE_SIZE);
  if (params.has("max_texture")) maxTexture = Math.min(maxTexture, Math.max(1, Number(params.get("max_texture")) | 0));
  api.maxTexture = maxTexture;
  manifest = await (await fetchOk("manifest.json")).json();
  if (manifest.format !== "aerotrace-web/1") throw new PageError(`manifest.json: not an aerotrace site (format ${manifest.format})`);
  manifest.textureOrder = Object.keys(manifest.textures);
  for (const name of ["trace.frag", "fullscreen.vert", "present.frag"]) shaders[name] = await (await fetchOk(`shaders/${name}`)).text();
  textures = {};
  for (const [name, t] of Object.entries(manifest.textures)) {
    textures[name] = wrapTexture(name, t, await (await fetchOk(t.file)).arrayBuffer());
  }
  sceneUniforms = { ...manifest.uniforms };
  manifest.textureOrder.forEach((name, unit) => { sceneUniforms[name] = unit; sceneUniforms[`shift_${name}`] = textures[name].shift; });
  if (manifest.far_field) farTextures = await farFieldTextures(manifest.far_field);
  present = new Program("present.frag", {}, "present.frag");
  resolution = new Resolution(manifest.resolution);
  const replay = params.has("replay") ? await loadPath(params.get("replay")) : null;
  const urlCamera = cameraFromUrl();
  fixed = checkCamera(urlCamera || manifest.camera);
  flight = flightFrom(fixed);
  listen();
  messageBox.hidden = true;
  draw(1);
  api.ready = true;
  // The page's ports of the desktop's rules, on plain data, for the parity tests (tests/test_web.py).
  api.parity = {
    flightStep, pathAt, frameStats,
    checkSamples: (samples) => { try { return checkSamples(samples, "path"); } catch (e) { return e.message; } },
    resolution: (frames) => { const r = new Resolution(manifest.resolution); return frames.map((f) => r.next(...f)); },
  };
  api.camera = () => currentCamera();
  api.stats = () => frameStats(frameLog);
  api.display = display;
  api.pixels = () => {       // the canvas as presented: RGBA rows bottom-up, base64
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    const data = new Uint8Array(canvas.width * canvas.height * 4);
    gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, data);
    let text = "";
    for (let i = 0; i < data.length; i += 0x8000) text += String.fromCharCode.apply(null, data.subarray(i, i + 0x8000));
    return { width: canvas.width, height: canvas.height, rgba: btoa(text) };
  };
  loop(replay);
}

start().catch((error) => {
  showMessage(error instanceof PageError ? error.message : `The viewer failed: ${error && error.message || error}`);
  if (!(error instanceof PageError)) console.error(error);
});
