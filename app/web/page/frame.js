// A frame in the desktop's passes (app/gpu/passes.py): a base pass that
// writes a depth routing each pixel to the trace pass it needs, the trace
// passes drawn with the depth test EQUAL and added (additive blend into
// RGBA32F: EXT_float_blend), or one pass (the default, see start); then the
// present pass (sRGB) into the canvas.
import { cameraUniforms } from "./camera.js";
import { drawLights } from "./lights.js";
import { FAR_FIELD_UNITS, HANDOFF_FORMATS, HANDOFF_UNITS, PAPER, SCENE_TEXTURES, SMOOTH } from "./contract.js";
import { Program } from "./program.js";
import { sampling } from "./textures.js";
import { elements, PageError, state } from "./state.js";

// A variant of the manifest (its shader file), compiled on first use with its uniforms.
function variant(name) {
  if (!state.programs[name]) {
    const p = new Program(name);
    p.setAll(state.sceneUniforms);
    if (state.manifest.variants[name].far) p.setAll(state.farUniforms);
    state.programs[name] = p;
  }
  return state.programs[name];
}

// The frame's float picture, what the base pass hands the trace passes
// (shaders/handoff.glsl, HANDOFF_UNITS' order), and a depth buffer.
export class Target {
  constructor(width, height) {
    const gl = state.gl;
    this.width = width; this.height = height;
    const texture = (filter, format = "RGBA32F") => {
      const tex = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, tex);
      gl.texStorage2D(gl.TEXTURE_2D, 1, gl[format], width, height);
      sampling(filter);
      return tex;
    };
    this.picture = texture(gl.getExtension("OES_texture_float_linear") ? gl.LINEAR : gl.NEAREST);   // upscaled
    this.handoff = Object.keys(HANDOFF_UNITS).map((name) => texture(gl.NEAREST, HANDOFF_FORMATS[name]));
    this.depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, this.depth);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_COMPONENT32F, width, height);
    const fbo = (colours) => {
      const f = gl.createFramebuffer();
      gl.bindFramebuffer(gl.FRAMEBUFFER, f);
      colours.forEach((tex, i) => gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + i, gl.TEXTURE_2D, tex, 0));
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, this.depth);
      gl.drawBuffers(colours.map((_, i) => gl.COLOR_ATTACHMENT0 + i));
      if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) {
        throw new PageError("the frame's float framebuffer is not complete on this browser");
      }
      return f;
    };
    this.base = fbo([this.picture, ...this.handoff]);
    this.fbo = fbo([this.picture]);
  }

  release() {
    const gl = state.gl;
    [this.base, this.fbo].forEach((f) => gl.deleteFramebuffer(f));
    [this.picture, ...this.handoff].forEach((t) => gl.deleteTexture(t));
    gl.deleteRenderbuffer(this.depth);
  }
}

function bindTextures(far) {
  const gl = state.gl;
  SCENE_TEXTURES.forEach((name, unit) => {
    gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(gl.TEXTURE_2D, state.textures[name].tex);
  });
  if (far) {
    for (const [name, unit] of Object.entries(FAR_FIELD_UNITS)) {
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(gl.TEXTURE_2D, state.farTextures[name]);
    }
  }
}

// One frame of camera cam into the lower-left width x height pixels of the
// target, at the time of day c (lights.js conditions) and the lights' time.
export function trace(cam, width, height, d, c, time) {
  const gl = state.gl, target = state.target;
  const frames = state.manifest.frames[d.paper ? PAPER : SMOOTH];     // site.frames
  const far = d.far_field && !d.paper && state.farTextures !== null;
  const first = frames[far ? "far" : "plain"];
  const uniforms = { ...cameraUniforms(cam, width, height), tile_origin: [0, 0], ambient: c.ambient,
                     extinction: c.extinction, sky: c.sky };
  bindTextures(far);
  if (d.grid || !state.classed) {             // one pass (the grid view, and by default)
    const p = variant(first[d.grid ? "grid" : "single"]);
    p.setAll(uniforms);
    gl.bindFramebuffer(gl.FRAMEBUFFER, target.fbo);
    p.draw(width, height);
  } else {
    classedPasses(first, frames, uniforms, width, height);
  }
  if (c.lit) drawLights(cam, width, height, c, time);
}

// The desktop's base pass and the trace passes after it.
function classedPasses(first, frames, uniforms, width, height) {
  const gl = state.gl, target = state.target;
  const base = variant(first.base);
  base.setAll(uniforms);
  gl.bindFramebuffer(gl.FRAMEBUFFER, target.base);
  gl.enable(gl.DEPTH_TEST);
  gl.depthFunc(gl.ALWAYS);
  gl.depthMask(true);
  base.draw(width, height);
  Object.values(HANDOFF_UNITS).forEach((unit, i) => {
    gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(gl.TEXTURE_2D, target.handoff[i]);
  });
  gl.bindFramebuffer(gl.FRAMEBUFFER, target.fbo);
  gl.depthFunc(gl.EQUAL);
  gl.depthMask(false);
  gl.enable(gl.BLEND);
  gl.blendFunc(gl.ONE, gl.ONE);
  for (const [name, depth] of frames.later) {
    const p = variant(name);
    p.setAll({ ...uniforms, ...HANDOFF_UNITS, pass_depth: depth });
    p.draw(width, height);
  }
  gl.disable(gl.BLEND);
  gl.disable(gl.DEPTH_TEST);
  gl.depthMask(true);
}

// The traced part of the picture, upscaled to the canvas through the sRGB curve.
export function presentFrame(traced, d) {
  const gl = state.gl, canvas = elements.canvas;
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.activeTexture(gl.TEXTURE0);
  gl.bindTexture(gl.TEXTURE_2D, state.target.picture);
  state.present.setAll({ frame: 0, traced, screen: [canvas.width, canvas.height], heat: d.heat,
                         heat_max: state.manifest.heat_max });
  state.present.draw(canvas.width, canvas.height);
}
