// The camera (app/camera.py): checked as the desktop checks it, its
// basis and rays, and the one a URL gives.
import { cross, dot, isVector, normalise, radians, scale3, sub } from "./maths.js";
import { PageError, params, state } from "./state.js";
import { urlNumber, urlVector } from "./url.js";

// Camera.validate: the camera checked, its up vector made a unit one (scaled
// first, so that no square overflows); the limits are the manifest's.
export function checkCamera(cam) {
  const lim = state.manifest.limits;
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
export function cameraUniforms(cam, width, height) {
  const [forward, right, up] = basis(cam);
  const half = Math.tan(radians(cam.fov) / 2), aspect = width / height;
  const dir00 = sub(sub(forward, scale3(right, half * aspect)), scale3(up, half));
  const size = state.manifest.uniforms.cell_size, origin = state.manifest.origin;
  const cell = [0, 1].map((i) => Math.floor((cam.eye[i] - origin[i]) / size));
  const local = [0, 1].map((i) => cam.eye[i] - (origin[i] + cell[i] * size));
  return { eye_cell: cell, eye_local: [local[0], local[1], cam.eye[2]], dir00,
           ddx: scale3(right, 2 * half * aspect / width), ddy: scale3(up, 2 * half / height) };
}

export const sameCamera = (a, b) => !!a && !!b && a.fov === b.fov &&
  [0, 1, 2].every((i) => a.eye[i] === b.eye[i] && a.look_at[i] === b.look_at[i] && a.up[i] === b.up[i]);

// The URL's camera (eye=x,y,z&look_at=x,y,z&up=x,y,z&fov=deg), or null where it gives none.
export function cameraFromUrl() {
  if (!params.has("eye") && !params.has("look_at")) return null;
  const given = (name) => {
    const v = urlVector(name, null);
    if (v === null) throw new PageError(`the URL gives no ${name}=x,y,z`);
    return v;
  };
  return checkCamera({ eye: given("eye"), look_at: given("look_at"), up: urlVector("up", [0, 0, 1]),
                       fov: urlNumber("fov", state.manifest.camera.fov) });
}
