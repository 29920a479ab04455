// The page's SH: the basis against FORMAT.md's table, orthonormality, and the light's rotation
// against `prts light --rotate` (the C++ rotation the bake's tools use).
import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { evalSh, rotateLight, rotationYawPitch } from "../src/sh.js";
import { PRTS, seededRandom } from "./helpers.js";

const random = seededRandom(99);
function direction() {
  const z = 2 * random() - 1;
  const phi = 2 * Math.PI * random();
  const s = Math.sqrt(1 - z * z);
  return [s * Math.cos(phi), s * Math.sin(phi), z];
}

test("the sixteen functions of lmax 3 are FORMAT.md's table", () => {
  const table = ([x, y, z]) => [
    0.282095, -0.488603 * y, 0.488603 * z, -0.488603 * x,
    1.092548 * x * y, -1.092548 * y * z, 0.315392 * (3 * z * z - 1), -1.092548 * x * z, 0.546274 * (x * x - y * y),
    -0.590044 * y * (3 * x * x - y * y), 2.890611 * x * y * z, -0.457046 * y * (5 * z * z - 1), 0.373176 * z * (5 * z * z - 3),
    -0.457046 * x * (5 * z * z - 1), 1.445306 * z * (x * x - y * y), -0.590044 * x * (x * x - 3 * y * y),
  ];
  const y = new Float64Array(16);
  for (let i = 0; i < 200; ++i) {
    const d = direction();
    evalSh(3, ...d, y);
    table(d).forEach((v, k) => assert.ok(Math.abs(y[k] - v) < 2e-6, `k ${k}: ${y[k]} against ${v}`));
  }
});

test("the basis up to lmax 7 is orthonormal over the sphere", () => {
  // Gauss-Legendre in z is exact for these degrees; here a fine midpoint rule suffices to 1e-4.
  const lmax = 7;
  const n = (lmax + 1) ** 2;
  const gram = new Float64Array(n * n);
  const y = new Float64Array(n);
  const nz = 400;
  const nphi = 64;
  for (let i = 0; i < nz; ++i) {
    const z = -1 + (2 * (i + 0.5)) / nz;
    const s = Math.sqrt(1 - z * z);
    for (let j = 0; j < nphi; ++j) {
      const phi = (2 * Math.PI * j) / nphi;
      evalSh(lmax, s * Math.cos(phi), s * Math.sin(phi), z, y);
      const w = ((2 / nz) * 2 * Math.PI) / nphi;
      for (let a = 0; a < n; ++a) for (let b = 0; b < n; ++b) gram[a * n + b] += w * y[a] * y[b];
    }
  }
  for (let a = 0; a < n; ++a)
    for (let b = 0; b < n; ++b) assert.ok(Math.abs(gram[a * n + b] - (a === b ? 1 : 0)) < 1e-3, `<Y${a}, Y${b}> = ${gram[a * n + b]}`);
});

test("a rotated light is the light seen along R^-1: band 1 turns like a direction", () => {
  // Band 1 of f(w) = w . v has coefficients proportional to (-v_y, v_z, -v_x); f(R^-1 w) = w . (R v).
  const v = [0.3, -0.5, 0.8];
  const c = Math.sqrt((4 * Math.PI) / 3);
  const light = { lmax: 1, coeffs: new Float32Array(12) };
  for (let ch = 0; ch < 3; ++ch) light.coeffs.set([0, -v[1] * c, v[2] * c, -v[0] * c], 4 * ch);
  const r = rotationYawPitch(50, -20);
  const rv = [0, 1, 2].map((i) => r[3 * i] * v[0] + r[3 * i + 1] * v[1] + r[3 * i + 2] * v[2]);
  const turned = rotateLight(light, 50, -20).coeffs;
  const expected = [0, -rv[1] * c, rv[2] * c, -rv[0] * c];
  for (let k = 0; k < 4; ++k) assert.ok(Math.abs(turned[k] - expected[k]) < 1e-5, `k ${k}`);
});

for (const [env, lmax, yaw, pitch] of [["sky", 3, 70, 25], ["sky", 7, -135, 60], ["constant:2", 2, 33, -80]]) {
  test(`rotating ${env} (lmax ${lmax}) by ${yaw}, ${pitch} gives prts light --rotate's coefficients`, () => {
    const light = (rotate) => {
      const j = JSON.parse(execFileSync(PRTS, ["light", env, "--lmax", String(lmax), "--rotate", rotate, "--json"]));
      return Float32Array.from([...j.r, ...j.g, ...j.b]);
    };
    const ours = rotateLight({ lmax, coeffs: light("0") }, yaw, pitch).coeffs;
    const theirs = light(`${yaw},${pitch}`);
    const scale = Math.max(...theirs.map(Math.abs));
    theirs.forEach((v, k) => assert.ok(Math.abs(ours[k] - v) <= 2e-6 * scale, `k ${k}: ${ours[k]} against ${v}`));
  });
}
