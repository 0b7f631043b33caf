// The scene's textures and the far-field pyramid, uploaded from the site's files.
import { FAR_FIELD_UNITS, WRAP_WIDTH } from "./contract.js";
import { fetchOk } from "./files.js";
import { api, PageError, state } from "./state.js";

// A bound texture's filter (both ways) and edge clamping.
export function sampling(filter) {
  const gl = state.gl;
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, filter);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, filter);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
}

// A flat array as a texture of rows at most maxTexture wide (packing.wrap_rows:
// item k at (k % width, k / width)); the width stays a power of two.
function wrapTexture(name, info, buffer) {
  const gl = state.gl, maxTexture = state.maxTexture;
  const Array_ = info.type === "u32" ? Uint32Array : Float32Array;
  const data = new Array_(buffer);
  const limit = Math.min(maxTexture, WRAP_WIDTH);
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
  gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, width, rows, format, info.type === "u32" ? gl.UNSIGNED_INT : gl.FLOAT,
                   padded);
  sampling(gl.NEAREST);
  return { tex, shift: Math.log2(width) };
}

// The scene's textures by name (manifest.textures).
export async function sceneTextures() {
  const out = {};
  for (const [name, t] of Object.entries(state.manifest.textures)) {
    out[name] = wrapTexture(name, t, await (await fetchOk(t.file)).arrayBuffer());
  }
  return out;
}

// The far-field pyramid (app/gpu/farfield.py): the coarse pyramid's levels
// and the fine levels below them, one RGBA PNG per level (colour premultiplied
// by coverage, sRGB-encoded; coverage linear), rows bottom-up as uploaded.
async function levelsTexture(files, first, w, h) {
  const gl = state.gl, tex = gl.createTexture();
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
  sampling(gl.LINEAR);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
  return tex;
}

function texelTexture(format, type, texel) {
  const gl = state.gl, tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texImage2D(gl.TEXTURE_2D, 0, format, 1, 1, 0, format === gl.R8 ? gl.RED : gl.RGBA, type, texel);
  sampling(gl.NEAREST);
  return tex;
}

// The far field's textures in unit order (coarse, fine, resident), its
// uniforms set in state.farUniforms; null where even its top levels are too
// large.  The page's fine window spans the whole map, every block resident,
// where its base fits the texture limit; elsewhere the taps read the coarse
// pyramid alone, from its first level that fits (each level is the exact
// average of the one below: the pyramid of a coarser bake).
export async function farFieldTextures(far) {
  const gl = state.gl, maxTexture = state.maxTexture;
  const coarseSize = far.size.map((v) => v >> far.coarse_level);
  let first = 0;
  while (first < far.coarse.length - 1 && Math.max(...coarseSize) >> first > maxTexture) ++first;
  const [w, h] = coarseSize.map((v) => v >> first);
  if (Math.max(w, h) > maxTexture) return null;
  const fine = far.fine.length > 0 && Math.max(...far.size) <= maxTexture;
  state.farUniforms = { ...far.uniforms, far_coarse: far.uniforms.far_coarse + first,
                        far_fine: fine ? far.uniforms.far_fine : 0, ...FAR_FIELD_UNITS };
  api.farFirstLevel = fine ? 0 : far.coarse_level + first;
  return {   // by sampler (contract.FAR_FIELD_SAMPLERS)
    farfield: await levelsTexture(far.coarse, first, w, h),
    farfine: fine ? await levelsTexture(far.fine, 0, ...far.size)
                  : texelTexture(gl.RGBA8, gl.UNSIGNED_BYTE, new Uint8Array(4)),
    far_resident: texelTexture(gl.R8, gl.UNSIGNED_BYTE, new Uint8Array([fine ? 255 : 0])),
  };
}
