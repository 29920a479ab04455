// Glossy exit radiance for a GPU (FORMAT.md, GLOS; the loader's formula, format/include/prts/glossy.h):
//   L_spec,c = sum_i T_c,i k_i(n, v),   k = F0_c * scale + bias,
// with T = M l the transferred radiance and k the BRDF kernel's SH in the world frame. The loader
// builds k by rotating the kernel's local-frame table (normal z, view in the xz-plane) about (n, v).
// A shader does not rotate SH; it samples instead. For band l, take 2l+1 fixed local directions d_j
// on a cone about z (polar angle theta_l, azimuths 2 pi j / (2l+1)) and the matrix A_jm = Y_lm(d_j).
// A band-l function g with local coefficients c has values g(d_j) = (A c)_j, so c = A^-1 g(d), and
//   sum_m T_local,lm k_local,lm = k_local,l^T A^-1 T(R d_j)_band l = sum_j e_lj f_lj,
// with e_l = A^-T k_local,l (per table entry, computed here once) and f_lj = sum_m T_lm Y_lm(R d_j),
// the transferred radiance's band l seen in world direction R d_j (R: local to world). Exact for any
// lmax; A is invertible when no P_l^|m|(cos theta_l) vanishes (the 2l+1 azimuths make the trigonometric
// part a discrete Fourier basis), and theta_l is chosen below for the best conditioned A.
// Normalised Phong is zonal about the mirror direction r: L_spec,c = F0_c sum_lm Lambda_l T_c,lm Y_lm(r).
import { evalSh } from "./sh.js";

export const GGX_ROUGHNESS_STEPS = 33;
export const GGX_ELEVATION_STEPS = 65;

// glTF's height-correlated Smith visibility, G / (4 n.l n.v).
function smithVisibility(nl, nv, alpha2) {
  const gv = nl * Math.sqrt(nv * nv * (1 - alpha2) + alpha2);
  const gl = nv * Math.sqrt(nl * nl * (1 - alpha2) + alpha2);
  return gv + gl > 0 ? 0.5 / (gv + gl) : 0;
}

/** One roughness row of the GGX kernel's local coefficients, as the loader's GgxTable builds it
 * (the same strata and weights): per elevation e, Float64Array scale and bias of (lmax+1)^2 with the
 * m < 0 entries zero. */
export function ggxRow(lmax, r) {
  const kU = 96;
  const kW = 48;
  const count = (lmax + 1) ** 2;
  const roughness = r / (GGX_ROUGHNESS_STEPS - 1);
  const alpha = Math.max(1e-3, roughness * roughness);
  const alpha2 = alpha * alpha;
  const y = new Float64Array(count);
  const row = [];
  for (let e = 0; e < GGX_ELEVATION_STEPS; ++e) {
    const t = ((Math.PI / 2) * e) / (GGX_ELEVATION_STEPS - 1);
    const v = [Math.sin(t), 0, Math.cos(t)];
    const scale = new Float64Array(count);
    const bias = new Float64Array(count);
    for (let iu = 0; iu < kU; ++iu) {
      const q = (iu + 0.5) / kU;
      const tail = (1 - q) ** 3;
      const duDq = 3 * (1 - q) * (1 - q);
      const cosH = 1 / Math.sqrt(1 + (alpha2 * (1 - tail)) / tail);
      const sinH = Math.sqrt(Math.max(0, 1 - cosH * cosH));
      for (let iw = 0; iw < kW; ++iw) {
        const phi = (2 * Math.PI * (iw + 0.5)) / kW;
        const h = [sinH * Math.cos(phi), sinH * Math.sin(phi), cosH];
        const vh = v[0] * h[0] + v[1] * h[1] + v[2] * h[2];
        if (vh <= 0) continue;
        const s = [2 * vh * h[0] - v[0], 2 * vh * h[1] - v[1], 2 * vh * h[2] - v[2]];
        if (s[2] <= 0) continue;
        const weight = (((4 * smithVisibility(s[2], v[2], alpha2) * s[2] * vh) / cosH) * duDq) / (kU * kW);
        const fresnel = (1 - vh) ** 5;
        evalSh(lmax, s[0], s[1], s[2], y);
        for (let l = 0; l <= lmax; ++l)
          for (let m = 0; m <= l; ++m) {
            const k = l * (l + 1) + m;
            scale[k] += weight * (1 - fresnel) * y[k];
            bias[k] += weight * fresnel * y[k];
          }
      }
    }
    // The loader keeps the table in single precision.
    row.push({ scale: Float64Array.from(scale, Math.fround), bias: Float64Array.from(bias, Math.fround) });
  }
  return row;
}

// Solves the n x n system M x = b (row-major M) by Gaussian elimination with partial pivoting.
function solve(M, b, n) {
  const a = Array.from({ length: n }, (_, i) => [...M.slice(i * n, i * n + n), b[i]]);
  for (let c = 0; c < n; ++c) {
    let p = c;
    for (let r = c + 1; r < n; ++r) if (Math.abs(a[r][c]) > Math.abs(a[p][c])) p = r;
    [a[c], a[p]] = [a[p], a[c]];
    for (let r = 0; r < n; ++r) {
      if (r === c) continue;
      const f = a[r][c] / a[c][c];
      for (let k = c; k <= n; ++k) a[r][k] -= f * a[c][k];
    }
  }
  return a.map((row, i) => row[n] / row[i]);
}

/** The band directions: for each band l, 2l+1 local unit directions (index l^2 + j), on the cone whose
 * A_l is best conditioned, and the transposes A_l^T (row-major) that kernelWeights solves with. */
export function bandDirections(lmax) {
  const count = (lmax + 1) ** 2;
  const dirs = new Float64Array(3 * count);
  const transposes = [];
  const y = new Float64Array(count);
  for (let l = 0; l <= lmax; ++l) {
    const n = 2 * l + 1;
    let best = null;
    for (let theta = 0.5; theta < 1.55; theta += 0.05) {
      const points = Array.from({ length: n }, (_, j) => {
        const phi = (2 * Math.PI * j) / n;
        return [Math.sin(theta) * Math.cos(phi), Math.sin(theta) * Math.sin(phi), Math.cos(theta)];
      });
      const at = new Float64Array(n * n); // A^T: row m, column j
      points.forEach((d, j) => {
        evalSh(lmax, d[0], d[1], d[2], y);
        for (let m = 0; m < n; ++m) at[m * n + j] = y[l * l + m];
      });
      // Conditioning: the smallest row norm of A after scaling by the largest (the rows of A^T are
      // orthogonal for equispaced azimuths, so this is the ratio of singular values).
      let lo = Infinity;
      let hi = 0;
      for (let m = 0; m < n; ++m) {
        let s = 0;
        for (let j = 0; j < n; ++j) s += at[m * n + j] ** 2;
        lo = Math.min(lo, s);
        hi = Math.max(hi, s);
      }
      if (!best || lo / hi > best.ratio) best = { ratio: lo / hi, points, at };
    }
    best.points.forEach((d, j) => dirs.set(d, 3 * (l * l + j)));
    transposes.push(best.at);
  }
  return { lmax, dirs, transposes };
}

/** e = A^-T k per band for a local kernel k ((lmax+1)^2, m < 0 entries zero): the weights of the
 * transferred radiance's band values at the band directions. */
export function kernelWeights(directions, local) {
  const out = new Float64Array(local.length);
  for (let l = 0; l <= directions.lmax; ++l) {
    const n = 2 * l + 1;
    const e = solve(directions.transposes[l], local.slice(l * l, l * l + n), n);
    out.set(e, l * l);
  }
  return out;
}

/** Lambda_l of the normalised Phong lobe of exponent N (the loader's PhongZonal). */
export function phongZonal(exponent, lmax) {
  const integral = [];
  for (let l = 0; l <= lmax; ++l)
    integral.push(l === 0 ? 1 / (exponent + 1) : l === 1 ? 1 / (exponent + 2) : ((exponent - l + 2) / (exponent + l + 1)) * integral[l - 2]);
  return integral.map((v) => v * (exponent + 1));
}

/**
 * The GGX weights table a shader samples, filled row by row as vertices need them: per roughness
 * step r (33) and elevation e (65), the kernel weights of scale then bias ((lmax+1)^2 each), packed
 * into RGBA texels: texelsPerEntry = ceil(2 (lmax+1)^2 / 4) per entry, rows of 65 entries.
 */
export class GgxWeights {
  constructor(lmax) {
    this.lmax = lmax;
    this.count = (lmax + 1) ** 2;
    this.texelsPerEntry = Math.ceil((2 * this.count) / 4);
    this.width = GGX_ELEVATION_STEPS * this.texelsPerEntry;
    this.height = GGX_ROUGHNESS_STEPS;
    this.data = new Float32Array(4 * this.width * this.height);
    this.directions = bandDirections(lmax);
    this.built = new Set();
  }

  /** Builds the rows a roughness needs (its two neighbours on the grid); true if any was new. */
  need(roughness) {
    const fr = Math.min(Math.max(roughness, 0), 1) * (GGX_ROUGHNESS_STEPS - 1);
    const r0 = Math.min(Math.floor(fr), GGX_ROUGHNESS_STEPS - 2);
    let changed = false;
    for (const r of [r0, r0 + 1]) {
      if (this.built.has(r)) continue;
      this.built.add(r);
      changed = true;
      ggxRow(this.lmax, r).forEach((cell, e) => {
        const at = 4 * (r * this.width + e * this.texelsPerEntry);
        this.data.set(kernelWeights(this.directions, cell.scale), at);
        this.data.set(kernelWeights(this.directions, cell.bias), at + this.count);
      });
    }
    return changed;
  }
}
