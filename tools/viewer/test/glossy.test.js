// The shader's glossy formula without the GPU: the band-direction weights give the same exit radiance
// as rotating the BRDF's local kernel into the world (sh.js's rotation, checked against the C++ one in
// sh.test.js), for random transferred radiance and frames at every lmax, and the GGX table rows are
// the loader's (a rough lobe integrates to its directional albedo).
import { test } from "node:test";
import assert from "node:assert/strict";
import { evalSh, shRotation } from "../src/sh.js";
import { bandDirections, kernelWeights, ggxRow, phongZonal } from "../src/glossy.js";
import { seededRandom } from "./helpers.js";

const random = seededRandom(2029);
const unit = () => {
  const z = 2 * random() - 1;
  const phi = 2 * Math.PI * random();
  const s = Math.sqrt(1 - z * z);
  return [s * Math.cos(phi), s * Math.sin(phi), z];
};
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const normalize = (a) => a.map((x) => x / Math.hypot(...a));

test("sampling the transferred radiance at the band directions equals rotating the kernel", () => {
  for (let lmax = 0; lmax <= 7; ++lmax) {
    const count = (lmax + 1) ** 2;
    const directions = bandDirections(lmax);
    for (let trial = 0; trial < 5; ++trial) {
      // A frame (x towards the view, z the normal) and its rotation, local to world.
      const n = unit();
      const x = normalize(cross(unit(), n));
      const yAxis = cross(n, x);
      const rotation = [x[0], yAxis[0], n[0], x[1], yAxis[1], n[1], x[2], yAxis[2], n[2]];
      const local = new Float64Array(count);
      for (let l = 0; l <= lmax; ++l) for (let m = 0; m <= l; ++m) local[l * (l + 1) + m] = random() - 0.5;
      const world = new Float64Array(count);
      const { blocks } = shRotation(rotation, lmax);
      for (let l = 0; l <= lmax; ++l)
        for (let a = 0; a < 2 * l + 1; ++a)
          for (let b = 0; b < 2 * l + 1; ++b) world[l * l + a] += blocks[l][a * (2 * l + 1) + b] * local[l * l + b];
      const transferred = Array.from({ length: count }, () => random() - 0.5);
      const expected = transferred.reduce((s, t, i) => s + t * world[i], 0);
      const e = kernelWeights(directions, local);
      const y = new Float64Array(count);
      let got = 0;
      for (let l = 0; l <= lmax; ++l)
        for (let j = 0; j < 2 * l + 1; ++j) {
          const d = directions.dirs.subarray(3 * (l * l + j), 3 * (l * l + j) + 3);
          const w = [0, 1, 2].map((r) => rotation[3 * r] * d[0] + rotation[3 * r + 1] * d[1] + rotation[3 * r + 2] * d[2]);
          evalSh(lmax, ...w, y);
          let f = 0;
          for (let m = 0; m < 2 * l + 1; ++m) f += transferred[l * l + m] * y[l * l + m];
          got += e[l * l + j] * f;
        }
      assert.ok(Math.abs(got - expected) < 1e-9 * (1 + Math.abs(expected)), `lmax ${lmax}: ${got} against ${expected}`);
    }
  }
});

test("a GGX row integrates as the loader's does: a white furnace at low roughness, energy lost as it rises", () => {
  // Band 0 of F0 = 1 (scale + bias) is the directional albedo over sqrt(4 pi). The loader's own
  // furnace test asks at least 0.97 at roughness 0.1; single scattering loses more as roughness rises.
  const albedo = (r, e) => {
    const cell = ggxRow(3, r)[e];
    return (cell.scale[0] + cell.bias[0]) * Math.sqrt(4 * Math.PI);
  };
  assert.ok(albedo(3, 0) >= 0.97 && albedo(3, 0) <= 1.0001, `${albedo(3, 0)}`);
  assert.ok(albedo(3, 48) >= 0.97, `${albedo(3, 48)}`);
  assert.ok(albedo(16, 0) < albedo(3, 0) && albedo(32, 0) < albedo(16, 0), "monotone in roughness");
  const row = ggxRow(3, 16);
  assert.ok(row[64].bias[0] > row[0].bias[0], "Fresnel rises towards grazing");
});

test("Phong's zonal factors follow the closed form at exponent 1 (the clamped cosine over pi)", () => {
  const lambda = phongZonal(1, 4);
  const expected = [1, 2 / 3, 1 / 4, 0, -1 / 24];
  lambda.forEach((v, l) => assert.ok(Math.abs(v - expected[l]) < 1e-12, `l ${l}: ${v}`));
});
