// Vectors of three numbers as arrays, and the scalar helpers the page's ports use.

export const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const scale3 = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const normalise = (a) => scale3(a, 1 / Math.sqrt(dot(a, a)));
export const radians = (d) => d * Math.PI / 180;
export const degrees = (r) => r * 180 / Math.PI;
export const clamp = (x, lo, hi) => Math.max(lo, Math.min(hi, x));
export const isVector = (v) => Array.isArray(v) && v.length === 3 && v.every(Number.isFinite);
