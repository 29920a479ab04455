// Real spherical harmonics in FORMAT.md's convention (orthonormal, Condon-Shortley phase, index
// k = l(l+1)+m, z the polar axis), and their rotation, so a runtime can turn a light it was given.
// The light's projection from an environment stays on the C++ side (`prts light`); rotating it is
// a linear map on each band, computed here exactly as the bake's ShRotation does.

const K = (() => {
  // K_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!)
  const k = [];
  for (let l = 0; l <= 7; ++l) {
    k.push([]);
    for (let m = 0; m <= l; ++m) {
      let ratio = 1;
      for (let i = l - m + 1; i <= l + m; ++i) ratio /= i;
      k[l].push(Math.sqrt(((2 * l + 1) / (4 * Math.PI)) * ratio));
    }
  }
  return k;
})();

/** Writes Y_0 .. Y_{(lmax+1)^2-1} at the unit direction (x, y, z) into `out`.
 * With z = cos(theta), x + iy = sin(theta) e^{i phi} and P_l^m = Q_l^m sin^m(theta):
 *   Y_l0 = K_l0 Q_l^0,  Y_l+-m = sqrt2 K_lm Q_l^m (Re | Im)(x + iy)^m,
 *   Q_m^m = (-1)^m (2m-1)!!,  Q_{m+1}^m = (2m+1) z Q_m^m,
 *   Q_l^m = ((2l-1) z Q_{l-1}^m - (l+m-1) Q_{l-2}^m) / (l-m): polynomials only, no trigonometry. */
export function evalSh(lmax, x, y, z, out) {
  let re = 1;
  let im = 0;
  let qmm = 1;
  for (let m = 0; m <= lmax; ++m) {
    let qPrev = 0;
    let q = qmm;
    for (let l = m; l <= lmax; ++l) {
      if (l === m + 1) {
        qPrev = q;
        q = (2 * m + 1) * z * qmm;
      } else if (l > m + 1) {
        const next = ((2 * l - 1) * z * q - (l + m - 1) * qPrev) / (l - m);
        qPrev = q;
        q = next;
      }
      const centre = l * (l + 1);
      if (m === 0) out[centre] = K[l][0] * q;
      else {
        const s = Math.SQRT2 * K[l][m] * q;
        out[centre + m] = s * re;
        out[centre - m] = s * im;
      }
    }
    const nextRe = re * x - im * y;
    im = re * y + im * x;
    re = nextRe;
    qmm *= -(2 * m + 1);
  }
  return out;
}

/** The rotation `prts render --light-rotate YAW,PITCH` applies, row-major: yaw about +y, then
 * pitch about +x (R = Ryaw Rpitch), in degrees. */
export function rotationYawPitch(yawDegrees, pitchDegrees) {
  const a = (yawDegrees * Math.PI) / 180;
  const b = (pitchDegrees * Math.PI) / 180;
  const [ca, sa, cb, sb] = [Math.cos(a), Math.sin(a), Math.cos(b), Math.sin(b)];
  const yaw = [ca, 0, sa, 0, 1, 0, -sa, 0, ca];
  const pitch = [1, 0, 0, 0, cb, -sb, 0, sb, cb];
  const r = new Array(9).fill(0);
  for (let i = 0; i < 3; ++i)
    for (let j = 0; j < 3; ++j) for (let k = 0; k < 3; ++k) r[3 * i + j] += yaw[3 * i + k] * pitch[3 * k + j];
  return r;
}

/** The block-diagonal map taking SH coefficients of f to those of f(R^-1 w), one (2l+1)^2 block per
 * band: M_ab = integral of Y_a(w) Y_b(R^-1 w), by Gauss-Legendre in z times the trapezoid rule in
 * phi, which is exact for these polynomials of degree 2 lmax. */
export function shRotation(rotation, lmax) {
  const nz = lmax + 1;
  const nphi = 2 * lmax + 2;
  const nodes = [];
  const weights = [];
  for (let i = 0; i < nz; ++i) {
    let z = Math.cos((Math.PI * (i + 0.75)) / (nz + 0.5));
    let dp = 1;
    for (let iter = 0; iter < 100; ++iter) {
      let p0 = 1;
      let p1 = z;
      for (let k = 2; k <= nz; ++k) [p0, p1] = [p1, ((2 * k - 1) * z * p1 - (k - 1) * p0) / k];
      dp = (nz * (z * p1 - p0)) / (z * z - 1);
      const dz = p1 / dp;
      z -= dz;
      if (Math.abs(dz) < 1e-15) break;
    }
    nodes.push(z);
    weights.push(2 / ((1 - z * z) * dp * dp));
  }
  const count = (lmax + 1) ** 2;
  const blocks = [];
  for (let l = 0; l <= lmax; ++l) blocks.push(new Float64Array((2 * l + 1) ** 2));
  const y = new Float64Array(count);
  const yr = new Float64Array(count);
  const r = rotation;
  for (let i = 0; i < nz; ++i) {
    const z = nodes[i];
    const s = Math.sqrt(Math.max(0, 1 - z * z));
    for (let j = 0; j < nphi; ++j) {
      const phi = (2 * Math.PI * j) / nphi;
      const w = [s * Math.cos(phi), s * Math.sin(phi), z];
      // R^-1 = R^T
      const wr = [0, 1, 2].map((a) => r[a] * w[0] + r[3 + a] * w[1] + r[6 + a] * w[2]);
      evalSh(lmax, w[0], w[1], w[2], y);
      evalSh(lmax, wr[0], wr[1], wr[2], yr);
      const weight = (weights[i] * 2 * Math.PI) / nphi;
      for (let l = 0; l <= lmax; ++l) {
        const n = 2 * l + 1;
        const base = l * l;
        const blk = blocks[l];
        for (let a = 0; a < n; ++a) for (let b = 0; b < n; ++b) blk[a * n + b] += weight * y[base + a] * yr[base + b];
      }
    }
  }
  return { lmax, blocks };
}

/** A light { lmax, coeffs (3 x (lmax+1)^2, channel-major R, G, B) } turned by yaw and pitch in
 * degrees, as `prts light --rotate` and `prts render --light-rotate` turn it. */
export function rotateLight(light, yawDegrees, pitchDegrees) {
  const { lmax } = light;
  const count = (lmax + 1) ** 2;
  const { blocks } = shRotation(rotationYawPitch(yawDegrees, pitchDegrees), lmax);
  const out = new Float32Array(3 * count);
  for (let c = 0; c < 3; ++c)
    for (let l = 0; l <= lmax; ++l) {
      const n = 2 * l + 1;
      const base = c * count + l * l;
      for (let a = 0; a < n; ++a) {
        let sum = 0;
        for (let b = 0; b < n; ++b) sum += blocks[l][a * n + b] * light.coeffs[base + b];
        out[base + a] = sum;
      }
    }
  return { lmax, coeffs: out };
}

/** The light truncated or zero-padded to band `lmax`. */
export function lightToLmax(light, lmax) {
  const from = (light.lmax + 1) ** 2;
  const to = (lmax + 1) ** 2;
  const coeffs = new Float32Array(3 * to);
  for (let c = 0; c < 3; ++c) for (let k = 0; k < Math.min(from, to); ++k) coeffs[c * to + k] = light.coeffs[c * from + k];
  return { lmax, coeffs };
}
