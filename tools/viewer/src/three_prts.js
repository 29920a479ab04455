// A three.js object for a .prts bake: one mesh per cluster, relit in the vertex shader.
//
// Exit radiance per channel c is L_c = sum_k l_ck t_k (FORMAT.md), and the file stores
// t_k = min_k + q_k step_k with integer codes q. So
//   L_c = sum_k l_ck min_k + sum_k (l_ck step_k) q_k = bias_c + sum_k w_ck q_k,
// and the GPU needs only the raw 16-bit codes as vertex attributes (2 bytes per coefficient, no
// dequantized copy) and, per light, the weights w and the bias as uniforms: turning the light
// costs one uniform upload, not a pass over the vertices. Codes go in vec4 attributes, four
// coefficients each; WebGL 2 guarantees 16 attributes, one of which is the position (and one the
// texture coordinate in a textured bake), so a file with more coefficients than fit is shown up
// to the highest band that does.
//
// A textured bake (MATL) left the surface's albedo out of the transfer: each material's base
// colour, times its image at the vertex's texture coordinate, multiplies the radiance per pixel.
// A cluster's triangles are grouped by material, one three.js material each, all sharing the
// light's uniforms.
//
// A glossy bake (GLOS) adds the view-dependent specular of prts/glossy.h. Once per light change the
// CPU applies each CPCA cluster's mean and basis matrices to the light (Sloan et al. 2003's
// per-cluster work) into a float texture; per vertex the GPU sums them with the vertex's weights,
// T = M l, and per pixel it evaluates the BRDF's kernel against the interpolated T at the pixel's own
// view (glossy.js derives the sampling that stands in for rotating the kernel's SH).
import * as THREE from "three";
import { GgxWeights, bandDirections } from "./glossy.js";
import { dequantizeGlossy, matrixFloats, matrixIndex } from "./prts.js";
import { assembleLightmap } from "./lightmap.js";

const MAX_VERTEX_ATTRIBUTES = 16;
// WebGL 2 guarantees 15 vec4 varyings; the glossy shader's transferred radiance takes most of them.
const MIN_VARYING_VECTORS = 15;

/** The band count the diffuse shader can hold for `channels` transfer channels (lmax at most
 * `lmax`), beside the position and, when `textured`, the texture coordinate. */
export function shownLmax(lmax, channels, textured = false) {
  const room = MAX_VERTEX_ATTRIBUTES - 1 - (textured ? 1 : 0);
  let l = lmax;
  while (l > 0 && channels * Math.ceil((l + 1) ** 2 / 4) > room) --l;
  return l;
}

// The Narkowicz ACES fit and the sRGB curve, as `prts render` tone-maps.
const FRAGMENT = /* glsl */ `
precision highp float;
in vec3 vRadiance;
in vec2 vUv;
uniform float uExposure;
uniform vec3 uBase;
uniform sampler2D uMap;
out vec4 colour;
vec3 filmic(vec3 x) {
  x = max(x, 0.0);
  return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}
vec3 srgb(vec3 c) {
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}
void main() {
  vec3 albedo = uBase * texture(uMap, vUv).rgb;
  colour = vec4(srgb(filmic(albedo * vRadiance * uExposure)), 1.0);
}`;

function vertexShader(groups, channels, textured) {
  const attrs = channels * groups;
  let decl = "";
  for (let j = 0; j < attrs; ++j) decl += `in vec4 t${j};\n`;
  let sum = "";
  for (let c = 0; c < 3; ++c) {
    const terms = [];
    for (let g = 0; g < groups; ++g) {
      const j = (channels === 1 ? 0 : c) * groups + g;
      terms.push(`dot(uWeights[${c * groups + g}], t${j})`);
    }
    sum += `  r[${c}] = uBias[${c}] + ${terms.join(" + ")};\n`;
  }
  return /* glsl */ `
precision highp float;
${decl}
uniform vec4 uWeights[${3 * groups}];
uniform vec3 uBias;
out vec3 vRadiance;
out vec2 vUv;
void main() {
  vec3 r;
${sum}  vRadiance = r;
  vUv = ${textured ? "uv" : "vec2(0.0)"};
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;
}

// A texel bake's shaders (FORMAT.md, LMAP): the vertex passes its lightmap coordinates; the fragment
// filters the transfer bilinearly from the texel layers (four coefficients of one channel each, read
// with texelFetch: the float texels need no filtering extension, and the filter is prts render's,
// clamped at the map's edges) and dots it with the light, so a light change costs no texel work.
const LIGHTMAP_VERTEX = /* glsl */ `
precision highp float;
in vec2 lightmapUv;
out vec2 vLightmapUv;
out vec2 vUv;
void main() {
  vLightmapUv = lightmapUv;
  vUv = TEXTURED;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;

function lightmapFragment(groups, channels) {
  let sum = "";
  for (let c = 0; c < 3; ++c)
    for (let g = 0; g < groups; ++g)
      sum += `      r[${c}] += w * dot(uTexelWeights[${c * groups + g}], texelFetch(uTexels, ivec3(p, ${(channels === 1 ? 0 : c) * groups + g}), 0));\n`;
  return FRAGMENT.replace("in vec3 vRadiance;", "in vec2 vLightmapUv;\nuniform highp sampler2DArray uTexels;\nuniform int uSize;\nuniform vec4 uTexelWeights[" + 3 * groups + "];")
    .replace(
      "void main() {",
      `vec3 lightmapRadiance() {
  vec2 x = clamp(vLightmapUv, 0.0, 1.0) * float(uSize) - 0.5;
  vec2 f = floor(x), a = x - f;
  vec3 r = vec3(0.0);
  for (int cy = 0; cy < 2; ++cy)
    for (int cx = 0; cx < 2; ++cx) {
      ivec2 p = clamp(ivec2(f) + ivec2(cx, cy), ivec2(0), ivec2(uSize - 1));
      float w = (cx == 1 ? a.x : 1.0 - a.x) * (cy == 1 ? a.y : 1.0 - a.y);
${sum}    }
  return max(r, vec3(0.0));
}
void main() {
  vec3 vRadiance = lightmapRadiance();`,
    );
}

// The real SH of FORMAT.md up to LMAX in GLSL, by the recurrence sh.js derives (K: the constants
// K_lm, triangular by (l, m)).
function glslSh(lmax) {
  const k = [];
  for (let l = 0; l <= lmax; ++l)
    for (let m = 0; m <= l; ++m) {
      let ratio = 1;
      for (let i = l - m + 1; i <= l + m; ++i) ratio /= i;
      k.push(Math.sqrt(((2 * l + 1) / (4 * Math.PI)) * ratio).toPrecision(9));
    }
  const count = (lmax + 1) ** 2;
  return /* glsl */ `
const int LMAX = ${lmax};
const float K[${k.length}] = float[${k.length}](${k.join(", ")});
void evalSh(vec3 d, out float y[${count}]) {
  float re = 1.0, im = 0.0, qmm = 1.0;
  for (int m = 0; m <= LMAX; ++m) {
    float qPrev = 0.0, q = qmm;
    for (int l = m; l <= LMAX; ++l) {
      if (l == m + 1) {
        qPrev = q;
        q = float(2 * m + 1) * d.z * qmm;
      } else if (l > m + 1) {
        float next = (float(2 * l - 1) * d.z * q - float(l + m - 1) * qPrev) / float(l - m);
        qPrev = q;
        q = next;
      }
      int c = l * (l + 1);
      if (m == 0) y[c] = K[l * (l + 1) / 2] * q;
      else {
        float s = 1.41421356 * K[l * (l + 1) / 2 + m] * q;
        y[c + m] = s * re;
        y[c - m] = s * im;
      }
    }
    float nextRe = re * d.x - im * d.y;
    im = re * d.y + im * d.x;
    re = nextRe;
    qmm *= -float(2 * m + 1);
  }
}`;
}

// A glossy cluster's transfer codes live in a texture of its own (uTransfer, TRANSFER_TEXTURE_WIDTH
// texels a row), channels x groups texels per vertex in vertex order, fetched by gl_VertexID: with
// the glossy attributes, an RGB file's codes would not fit WebGL's 16 vertex attributes.
const TRANSFER_TEXTURE_WIDTH = 4096;

// Per vertex: the diffuse exit radiance (as vertexShader, from uTransfer), and T = sum over the
// cluster's K + 1 terms of w_term (M_term l) read from uClusterLight (row: the cluster; per term and
// channel ceil(KG / 4) texels), packed channel-major into vT.
function glossyVertexShader(groups, channels, textured, basis, lmax) {
  const count = (lmax + 1) ** 2;
  const perChannel = Math.ceil(count / 4);
  const packed = Math.ceil((3 * count) / 4);
  const weightGroups = Math.ceil(basis / 4);
  const perVertex = channels * groups;
  let decl = "";
  for (let j = 0; j < weightGroups; ++j) decl += `in vec4 w${j};\n`;
  let fetch = "";
  for (let j = 0; j < perVertex; ++j)
    fetch += `  vec4 t${j} = texelFetch(uTransfer, ivec2((gl_VertexID * ${perVertex} + ${j}) % ${TRANSFER_TEXTURE_WIDTH}, (gl_VertexID * ${perVertex} + ${j}) / ${TRANSFER_TEXTURE_WIDTH}), 0);\n`;
  let diffuse = "";
  for (let c = 0; c < 3; ++c) {
    const terms = [];
    for (let g = 0; g < groups; ++g) terms.push(`dot(uWeights[${c * groups + g}], t${(channels === 1 ? 0 : c) * groups + g})`);
    diffuse += `  r[${c}] = uBias[${c}] + ${terms.join(" + ")};\n`;
  }
  let weights = "  float w[" + (basis + 1) + "];\n  w[0] = 1.0;\n";
  for (let k = 0; k < basis; ++k) weights += `  w[${k + 1}] = w${k >> 2}.${"xyzw"[k & 3]};\n`;
  let unpack = "";
  for (let i = 0; i < 3 * count; ++i) unpack += `  vT[${i >> 2}].${"xyzw"[i & 3]} = T[${i}];\n`;
  return /* glsl */ `
precision highp float;
precision highp sampler2D;
${decl}in float cpcaCluster;
in vec4 specular;
uniform vec4 uWeights[${3 * groups}];
uniform vec3 uBias;
uniform sampler2D uClusterLight;
uniform sampler2D uTransfer;
out vec4 vT[${packed}];
out vec4 vA; // diffuse radiance, the BRDF parameter
out vec4 vB; // normal, F0 red
out vec2 vC; // F0 green and blue
out vec2 vUv;
void main() {
${fetch}  vec3 r;
${diffuse}  vA = vec4(r, specular.w);
  vB = vec4(normal, specular.x);
  vC = specular.yz;
${weights}  float T[${3 * count}];
  int row = int(cpcaCluster + 0.5);
  for (int c = 0; c < 3; ++c)
    for (int g = 0; g < ${perChannel}; ++g) {
      vec4 sum = vec4(0.0);
      for (int term = 0; term <= ${basis}; ++term)
        sum += w[term] * texelFetch(uClusterLight, ivec2((term * 3 + c) * ${perChannel} + g, row), 0);
      for (int i = 0; i < 4; ++i)
        if (4 * g + i < ${count}) T[c * ${count} + 4 * g + i] = sum[i];
    }
${unpack}  vUv = ${textured ? "uv" : "vec2(0.0)"};
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`;
}

// Per pixel: the view from the eye to the pixel's surface point (its world position rebuilt from
// the depth, which spares a varying), the kernel, and diffuse + specular tone-mapped as FRAGMENT.
function glossyFragmentShader(lmax, model) {
  const count = (lmax + 1) ** 2;
  const packed = Math.ceil((3 * count) / 4);
  const directions = bandDirections(lmax).dirs;
  const dirs = [];
  for (let i = 0; i < count; ++i) dirs.push(`vec3(${[0, 1, 2].map((a) => directions[3 * i + a].toPrecision(9)).join(", ")})`);
  let unpack = "";
  for (let i = 0; i < 3 * count; ++i) unpack += `  T[${i}] = vT[${i >> 2}].${"xyzw"[i & 3]};\n`;
  const texels = Math.ceil((2 * count) / 4);
  let table = "";
  for (let t = 0; t < texels; ++t)
    for (let i = 0; i < 4; ++i) if (4 * t + i < 2 * count) table += `      E[${4 * t + i}] += wt * texel${t}.${"xyzw"[i]};\n`;
  let fetch = "";
  for (let t = 0; t < texels; ++t) fetch += `      vec4 texel${t} = texelFetch(uGgx, ivec2((e0 + de) * ${texels} + ${t}, r0 + dr), 0);\n`;
  let bands = "";
  for (let i = 0; i < count; ++i) {
    const l = Math.floor(Math.sqrt(i));
    bands += `  evalSh(D[${i}].x * x + D[${i}].y * yb + D[${i}].z * n, y);\n`;
    for (let c = 0; c < 3; ++c) {
      const f = [];
      for (let m = 0; m < 2 * l + 1; ++m) f.push(`T[${c * count + l * l + m}] * y[${l * l + m}]`);
      bands += `  spec[${c}] += (${f.join(" + ")}) * (f0[${c}] * E[${i}] + E[${count + i}]);\n`;
    }
  }
  let phong = "";
  for (let c = 0; c < 3; ++c) {
    const terms = [];
    for (let l = 0; l <= lmax; ++l)
      for (let m = -l; m <= l; ++m) terms.push(`lambda[${l}] * T[${c * count + l * (l + 1) + m}] * y[${l * (l + 1) + m}]`);
    phong += `  spec[${c}] = f0[${c}] * (${terms.join(" + ")});\n`;
  }
  return /* glsl */ `
precision highp float;
precision highp sampler2D;
in vec4 vT[${packed}];
in vec4 vA;
in vec4 vB;
in vec2 vC;
in vec2 vUv;
uniform float uExposure;
uniform vec3 uBase;
uniform sampler2D uMap;
uniform sampler2D uGgx;
uniform mat4 uInverseViewProjection;
uniform vec2 uViewport;
out vec4 colour;
const float PI = 3.14159265358979;
const vec3 D[${count}] = vec3[${count}](${dirs.join(", ")});
${glslSh(lmax)}
vec3 filmic(vec3 x) {
  x = max(x, 0.0);
  return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}
vec3 srgb(vec3 c) {
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}
// A unit vector perpendicular to the unit vector n (the loader's choice of axis).
vec3 anyPerpendicular(vec3 n) {
  vec3 axis = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
  return normalize(axis - dot(axis, n) * n);
}
void main() {
  float T[${3 * count}];
${unpack}  vec4 ndc = vec4(2.0 * gl_FragCoord.xy / uViewport - 1.0, 2.0 * gl_FragCoord.z - 1.0, 1.0);
  vec4 world = uInverseViewProjection * ndc;
  vec3 v = normalize(cameraPosition - world.xyz / world.w);
  vec3 n = normalize(vB.xyz);
  float nv = dot(n, v);
  if (nv < 0.0) { // seen from below its horizon: the grazing view above it
    v -= nv * n;
    v = dot(v, v) < 1e-12 ? anyPerpendicular(n) : normalize(v);
    nv = 0.0;
  }
  float f0[3] = float[3](vB.w, vC.x, vC.y);
  float parameter = vA.w;
  float y[${count}];
  float spec[3] = float[3](0.0, 0.0, 0.0);
${
  model === "phong"
    ? `  evalSh(normalize(2.0 * nv * n - v), y);
  float lambda[${lmax + 1}];
  lambda[0] = 1.0;
  ${lmax >= 1 ? "lambda[1] = (parameter + 1.0) / (parameter + 2.0);" : ""}
  for (int l = 2; l <= LMAX; ++l) lambda[l] = (parameter - float(l) + 2.0) / (parameter + float(l) + 1.0) * lambda[l - 2];
${phong}`
    : `  vec3 x = v - nv * n;
  x = length(x) < 1e-6 ? anyPerpendicular(n) : normalize(x);
  vec3 yb = cross(n, x);
  float fr = clamp(parameter, 0.0, 1.0) * 32.0, fe = acos(clamp(nv, 0.0, 1.0)) / (PI / 2.0) * 64.0;
  int r0 = min(int(fr), 31), e0 = min(int(fe), 63);
  float ar = fr - float(r0), ae = fe - float(e0);
  float E[${2 * count}];
  for (int i = 0; i < ${2 * count}; ++i) E[i] = 0.0;
  for (int dr = 0; dr < 2; ++dr)
    for (int de = 0; de < 2; ++de) {
      float wt = (dr == 1 ? ar : 1.0 - ar) * (de == 1 ? ae : 1.0 - ae);
${fetch}${table}    }
${bands}`
}  vec3 albedo = uBase * texture(uMap, vUv).rgb;
  vec3 radiance = max(albedo * vA.rgb + vec3(spec[0], spec[1], spec[2]), 0.0);
  colour = vec4(srgb(filmic(radiance * uExposure)), 1.0);
}`;
}

/** The environment drawn behind the mesh: a lat-long map (FORMAT.md's +x-centred convention,
 * three.js's equirect) looked up along R^T d, so it turns with the light. */
export function makeBackground() {
  const material = new THREE.ShaderMaterial({
    glslVersion: THREE.GLSL3,
    depthTest: false,
    depthWrite: false,
    uniforms: {
      uMap: { value: null },
      uToMap: { value: new THREE.Matrix3() },
      uInverseViewProjection: { value: new THREE.Matrix4() },
      uExposure: { value: 1 },
    },
    vertexShader: /* glsl */ `
out vec2 vNdc;
void main() { vNdc = position.xy; gl_Position = vec4(position.xy, 1.0, 1.0); }`,
    fragmentShader: /* glsl */ `
precision highp float;
in vec2 vNdc;
uniform sampler2D uMap;
uniform mat3 uToMap;
uniform mat4 uInverseViewProjection;
uniform float uExposure;
out vec4 colour;
const float PI = 3.14159265358979;
vec3 filmic(vec3 x) {
  x = max(x, 0.0);
  return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}
vec3 srgb(vec3 c) {
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}
void main() {
  vec4 near = uInverseViewProjection * vec4(vNdc, -1.0, 1.0);
  vec4 far = uInverseViewProjection * vec4(vNdc, 1.0, 1.0);
  vec3 d = normalize(uToMap * normalize(far.xyz / far.w - near.xyz / near.w));
  // u = atan2(z, x) / 2 pi + 0.5; the loader stores row 0 at the bottom, so v = 1 - theta / pi.
  vec2 uv = vec2(atan(d.z, d.x) / (2.0 * PI) + 0.5, 1.0 - acos(clamp(d.y, -1.0, 1.0)) / PI);
  colour = vec4(srgb(filmic(texture(uMap, uv).rgb * uExposure)), 1.0);
}`,
  });
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array([-1, -1, 0, 3, -1, 0, -1, 3, 0]), 3));
  const mesh = new THREE.Mesh(geometry, material);
  mesh.frustumCulled = false;
  mesh.renderOrder = -1;
  return mesh;
}

/**
 * A THREE.Group holding a .prts bake. Construct it with the file's info (from the reader), add
 * clusters as they are decoded (addCluster), and set the light (setLight) whenever it turns.
 */
export class PrtsObject extends THREE.Group {
  /** `maxVaryingVectors`: the WebGL context's MAX_VARYING_VECTORS (a glossy file shows the bands of
   * its specular that fit). */
  constructor(info, { maxVaryingVectors = MIN_VARYING_VECTORS } = {}) {
    super();
    this.info = info;
    const { lmax, channels } = info.meta;
    const textured = info.materials !== null && info.materials !== undefined;
    this.textured = textured;
    const glossy = info.glossy ?? null;
    this.glossy = glossy;
    // A glossy file's transfer is in a texture (glossyVertexShader), so all its bands are shown.
    this.lmax = glossy ? lmax : shownLmax(lmax, channels, textured);
    if (glossy) {
      // Varyings: the packed T, then diffuse + parameter, normal + F0 red, F0 green and blue, (uv).
      let l = lmax;
      while (l > 0 && Math.ceil((3 * (l + 1) ** 2) / 4) + 3 + (textured ? 1 : 0) > maxVaryingVectors) --l;
      this.glossyLmax = l;
    }
    this.coeffs = (this.lmax + 1) ** 2;
    this.groups = Math.ceil(this.coeffs / 4);
    // The light's uniforms, one set shared by every material.
    this.uniforms = {
      uWeights: { value: Array.from({ length: 3 * this.groups }, () => new THREE.Vector4()) },
      uBias: { value: new THREE.Vector3() },
      uExposure: { value: 1 },
    };
    if (glossy) this.setupGlossy(glossy);
    this.white = new THREE.DataTexture(new Uint8Array([255, 255, 255, 255]), 1, 1);
    this.white.needsUpdate = true;
    const shading = (base, map) =>
      new THREE.ShaderMaterial({
        glslVersion: THREE.GLSL3,
        uniforms: { ...this.uniforms, uBase: { value: new THREE.Color(...base) }, uMap: { value: map } },
        vertexShader: glossy
          ? glossyVertexShader(this.groups, channels, textured, glossy.basis, this.glossyLmax)
          : vertexShader(this.groups, channels, textured),
        fragmentShader: glossy ? glossyFragmentShader(this.glossyLmax, glossy.brdf) : FRAGMENT,
      });
    this.textures = [];
    this.clusterMaterials = []; // a glossy file's, one set per cluster (addCluster)
    this.materials = textured
      ? info.materials.materials.map((m) => shading(m.baseColour, this.white))
      : [shading([1, 1, 1], this.white)];
    /** Resolves once every image is on its material (at once without images). */
    this.ready = textured ? this.loadImages(info.materials) : Promise.resolve();
    this.wireMaterial = new THREE.MeshBasicMaterial({
      color: 0x000000,
      wireframe: true,
      transparent: true,
      opacity: 0.35,
      depthFunc: THREE.LessEqualDepth,
    });
    this.wires = [];
    this.meshes = [];
    this.vertexCount = 0;
    this.triangleCount = 0;
  }

  /** A texel bake, once its tiles are in (info.tiles): every cluster drawn from the lightmap instead
   * of its vertices, relit per pixel (lightmapFragment). */
  useLightmap(info) {
    const t = info.lightmap;
    const { channels, coeffs, stride } = info.meta;
    const groups = Math.ceil(coeffs / 4);
    const layers = channels * groups;
    const map = assembleLightmap(t, stride, info.tiles);
    const data = new Float32Array(4 * t.size * t.size * layers);
    for (let x = 0; x < t.size * t.size; ++x)
      for (let c = 0; c < channels; ++c)
        for (let k = 0; k < coeffs; ++k) data[4 * ((c * groups + (k >> 2)) * t.size * t.size + x) + (k & 3)] = map[x * stride + c * coeffs + k];
    const texels = new THREE.DataArrayTexture(data, t.size, t.size, layers);
    texels.format = THREE.RGBAFormat;
    texels.type = THREE.FloatType;
    texels.minFilter = texels.magFilter = THREE.NearestFilter;
    texels.generateMipmaps = false;
    texels.needsUpdate = true;
    this.textures.push(texels);
    this.texelGroups = groups;
    Object.assign(this.uniforms, {
      uTexels: { value: texels },
      uSize: { value: t.size },
      uTexelWeights: { value: Array.from({ length: 3 * groups }, () => new THREE.Vector4()) },
    });
    const lit = this.materials.map(
      (m) =>
        new THREE.ShaderMaterial({
          glslVersion: THREE.GLSL3,
          uniforms: { ...this.uniforms, uBase: m.uniforms.uBase, uMap: m.uniforms.uMap },
          vertexShader: LIGHTMAP_VERTEX.replace("TEXTURED", this.textured ? "uv" : "vec2(0.0)"),
          fragmentShader: lightmapFragment(groups, channels),
        }),
    );
    this.clusterMaterials.push(...lit);
    for (const mesh of this.meshes) mesh.material = Array.isArray(mesh.material) ? lit : lit[0];
  }

  // The glossy uniforms: the per-cluster light texture (filled by setLight), the GGX weights
  // (filled as vertices need their roughness), and what the pixel's world position is rebuilt with.
  setupGlossy(glossy) {
    const count = (this.glossyLmax + 1) ** 2;
    this.glossyCount = count;
    this.perChannel = Math.ceil(count / 4);
    const width = (glossy.basis + 1) * 3 * this.perChannel;
    const light = new THREE.DataTexture(new Float32Array(4 * width * glossy.clusters), width, glossy.clusters, THREE.RGBAFormat, THREE.FloatType);
    this.ggx = new GgxWeights(this.glossyLmax);
    const ggx = new THREE.DataTexture(this.ggx.data, this.ggx.width, this.ggx.height, THREE.RGBAFormat, THREE.FloatType);
    for (const t of [light, ggx]) {
      t.minFilter = t.magFilter = THREE.NearestFilter;
      t.needsUpdate = true;
    }
    Object.assign(this.uniforms, {
      uClusterLight: { value: light },
      uGgx: { value: ggx },
      uInverseViewProjection: { value: new THREE.Matrix4() },
      uViewport: { value: new THREE.Vector2(1, 1) },
    });
  }

  // The matrices' light, once per light change: for every cluster, term (mean, then each basis
  // matrix) and channel, the first (glossyLmax+1)^2 coefficients of M_term l.
  glossyLight(light) {
    const g = this.glossy;
    const { lmax } = this.info.meta;
    const k = (lmax + 1) ** 2;
    const packed = matrixFloats(g, this.info.meta);
    const lightCount = (light.lmax + 1) ** 2;
    const texture = this.uniforms.uClusterLight.value;
    const data = texture.image.data;
    const width = texture.image.width;
    for (let c = 0; c < g.clusters; ++c)
      for (let term = 0; term <= g.basis; ++term) {
        const matrix = term === 0 ? g.means.subarray(c * packed, (c + 1) * packed) : g.bases.subarray((c * g.basis + term - 1) * packed, (c * g.basis + term) * packed);
        for (let ch = 0; ch < 3; ++ch) {
          const at = 4 * (c * width + (term * 3 + ch) * this.perChannel);
          for (let i = 0; i < this.glossyCount; ++i) {
            let sum = 0;
            for (let j = 0; j < Math.min(k, lightCount); ++j) sum += matrix[matrixIndex(g, this.info.meta, ch, i, j)] * light.coeffs[ch * lightCount + j];
            data[at + i] = sum;
          }
        }
      }
    texture.needsUpdate = true;
  }

  // Decodes the material table's images (sRGB PNG or JPEG, as the input held them) and hands each
  // to the materials that use it; until then they show their base colour alone.
  async loadImages(table) {
    const wraps = { repeat: THREE.RepeatWrapping, clamp: THREE.ClampToEdgeWrapping, mirror: THREE.MirroredRepeatWrapping };
    await Promise.all(
      table.images.map(async (image, i) => {
        const bitmap = await createImageBitmap(new Blob([image.bytes], { type: image.mimeType }), { imageOrientation: "none" });
        table.materials.forEach((m, k) => {
          if (m.image !== i) return;
          const texture = new THREE.Texture(bitmap);
          texture.flipY = false; // texture coordinates have (0, 0) at the image's top left, as glTF's
          texture.colorSpace = THREE.SRGBColorSpace;
          texture.wrapS = wraps[m.wrap[0]];
          texture.wrapT = wraps[m.wrap[1]];
          texture.needsUpdate = true;
          this.textures.push(texture);
          this.materials[k].uniforms.uMap.value = texture;
        });
      }),
    );
  }

  /** Adds one decoded cluster (decodeCluster's result) as a mesh. */
  addCluster(cluster) {
    const { channels, stride, coeffs } = this.info.meta;
    const n = cluster.vertexCount;
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(cluster.positions, 3));
    if (cluster.uv) {
      // Triangles grouped by material (their corners share it), one draw each.
      geometry.setAttribute("uv", new THREE.BufferAttribute(cluster.uv, 2));
      const order = Array.from({ length: cluster.triangles.length / 3 }, (_, f) => f);
      const material = (f) => cluster.material[cluster.triangles[3 * f]];
      order.sort((a, b) => material(a) - material(b) || a - b);
      const sorted = new Uint16Array(cluster.triangles.length);
      order.forEach((f, i) => sorted.set(cluster.triangles.subarray(3 * f, 3 * f + 3), 3 * i));
      geometry.setIndex(new THREE.BufferAttribute(sorted, 1));
      for (let i = 0; i < order.length; ) {
        let j = i;
        while (j < order.length && material(order[j]) === material(order[i])) ++j;
        geometry.addGroup(3 * i, 3 * (j - i), material(order[i]));
        i = j;
      }
    } else {
      geometry.setIndex(new THREE.BufferAttribute(cluster.triangles, 1));
    }
    let materials = cluster.uv ? this.materials : this.materials[0];
    if (this.glossy) {
      // The transfer codes as a texture of the cluster's own, on materials that share every other uniform.
      const perVertex = channels * this.groups;
      const rows = Math.max(1, Math.ceil((n * perVertex) / TRANSFER_TEXTURE_WIDTH));
      const texels = new Float32Array(4 * TRANSFER_TEXTURE_WIDTH * rows);
      for (let p = 0; p < n; ++p)
        for (let c = 0; c < channels; ++c)
          for (let k = 0; k < this.coeffs; ++k) texels[4 * (p * perVertex + c * this.groups) + k] = cluster.codes[p * stride + c * coeffs + k];
      const transfer = new THREE.DataTexture(texels, TRANSFER_TEXTURE_WIDTH, rows, THREE.RGBAFormat, THREE.FloatType);
      transfer.minFilter = transfer.magFilter = THREE.NearestFilter;
      transfer.needsUpdate = true;
      this.textures.push(transfer);
      const own = (m) => {
        const material = new THREE.ShaderMaterial({
          glslVersion: THREE.GLSL3,
          uniforms: { ...m.uniforms, uTransfer: { value: transfer } },
          vertexShader: m.vertexShader,
          fragmentShader: m.fragmentShader,
        });
        this.clusterMaterials.push(material);
        return material;
      };
      materials = Array.isArray(materials) ? materials.map(own) : own(materials);
      this.addGlossyAttributes(geometry, cluster);
    } else {
      for (let c = 0; c < channels; ++c)
        for (let g = 0; g < this.groups; ++g) {
          const codes = new Uint16Array(4 * n);
          for (let p = 0; p < n; ++p)
            for (let i = 0; i < 4; ++i) {
              const k = 4 * g + i;
              if (k < this.coeffs) codes[4 * p + i] = cluster.codes[p * stride + c * coeffs + k];
            }
          geometry.setAttribute(`t${c * this.groups + g}`, new THREE.BufferAttribute(codes, 4, false));
        }
    }
    geometry.boundingBox = new THREE.Box3(
      new THREE.Vector3(...this.info.clusters[cluster.index].boundsLo),
      new THREE.Vector3(...this.info.clusters[cluster.index].boundsHi),
    );
    geometry.boundingSphere = geometry.boundingBox.getBoundingSphere(new THREE.Sphere());
    if (cluster.lightmapUv) geometry.setAttribute("lightmapUv", new THREE.BufferAttribute(cluster.lightmapUv, 2));
    const mesh = new THREE.Mesh(geometry, materials);
    mesh.name = `cluster ${cluster.index}`;
    this.meshes.push(mesh);
    if (this.glossy)
      mesh.onBeforeRender = (renderer, _scene, camera) => {
        this.uniforms.uInverseViewProjection.value.multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse).invert();
        renderer.getDrawingBufferSize(this.uniforms.uViewport.value);
      };
    const wire = new THREE.Mesh(geometry, this.wireMaterial);
    wire.visible = this.wireframe ?? false;
    wire.renderOrder = 1;
    this.wires.push(wire);
    this.add(mesh, wire);
    this.vertexCount += n;
    this.triangleCount += cluster.triangles.length / 3;
    return mesh;
  }

  // A glossy cluster's vertex attributes: normal, CPCA cluster, weights and specular, dequantized as
  // the C++ reader does; and the GGX weights its roughnesses need.
  addGlossyAttributes(geometry, cluster) {
    const n = cluster.vertexCount;
    const { basis } = this.glossy;
    const { weights, specular } = dequantizeGlossy(this.info, cluster);
    geometry.setAttribute("normal", new THREE.BufferAttribute(cluster.normals, 3));
    geometry.setAttribute("cpcaCluster", new THREE.BufferAttribute(Float32Array.from(cluster.glossyCluster), 1));
    for (let g = 0; g < Math.ceil(basis / 4); ++g) {
      const w = new Float32Array(4 * n);
      for (let p = 0; p < n; ++p) for (let i = 0; i < 4 && 4 * g + i < basis; ++i) w[4 * p + i] = weights[p * basis + 4 * g + i];
      geometry.setAttribute(`w${g}`, new THREE.BufferAttribute(w, 4));
    }
    geometry.setAttribute("specular", new THREE.BufferAttribute(specular, 4));
    if (this.glossy.brdf !== "ggx") return;
    let changed = false;
    for (let p = 0; p < n; ++p) changed = this.ggx.need(specular[4 * p + 3]) || changed;
    if (changed) this.uniforms.uGgx.value.needsUpdate = true;
  }

  set showWireframe(on) {
    this.wireframe = on;
    for (const w of this.wires) w.visible = on;
  }

  /** Lights the bake with radiance SH `light` = { lmax, coeffs: 3 x (lmax+1)^2, channel-major }. */
  setLight(light) {
    const { coeffs: fileCoeffs, channels } = this.info.meta;
    const { shMin, shStep } = this.info.quant;
    const count = (light.lmax + 1) ** 2;
    const used = Math.min(count, this.coeffs);
    const bias = [0, 0, 0];
    const weights = this.uniforms.uWeights.value;
    for (let c = 0; c < 3; ++c) {
      const t = channels === 1 ? 0 : c; // grey transfer serves all three light channels
      const w = new Float32Array(4 * this.groups);
      for (let k = 0; k < used; ++k) {
        const r = t * fileCoeffs + k;
        const l = light.coeffs[c * count + k];
        bias[c] += l * shMin[r];
        w[k] = l * shStep[r];
      }
      for (let g = 0; g < this.groups; ++g) weights[c * this.groups + g].fromArray(w, 4 * g);
    }
    this.uniforms.uBias.value.fromArray(bias);
    if (this.uniforms.uTexelWeights) {
      // The lightmap's texels are values, not codes: the light's coefficients are the weights.
      const texelWeights = this.uniforms.uTexelWeights.value;
      for (let c = 0; c < 3; ++c) {
        const w = new Float32Array(4 * this.texelGroups);
        for (let k = 0; k < Math.min(count, fileCoeffs); ++k) w[k] = light.coeffs[c * count + k];
        for (let g = 0; g < this.texelGroups; ++g) texelWeights[c * this.texelGroups + g].fromArray(w, 4 * g);
      }
    }
    if (this.glossy) this.glossyLight(light);
  }

  set exposure(e) {
    this.uniforms.uExposure.value = e;
  }

  dispose() {
    for (const child of this.children) child.geometry.dispose();
    for (const m of [...this.materials, ...this.clusterMaterials]) m.dispose();
    for (const t of this.textures) t.dispose();
    if (this.glossy) for (const u of ["uClusterLight", "uGgx"]) this.uniforms[u].value.dispose();
    this.white.dispose();
    this.wireMaterial.dispose();
  }
}

/** The camera `prts render` frames a bake with when the file names none: the bounds' centre
 * seen from direction (0.42, 0.75, 1), far enough that the bounding sphere fills 92 %. */
export function autoCamera(lo, hi, aspect, fovDegrees = 40) {
  const target = lo.map((v, i) => 0.5 * (v + hi[i]));
  const diagonal = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  const radius = 0.5 * Math.max(diagonal, 1e-6);
  const half = (fovDegrees * Math.PI) / 360;
  const fit = Math.min(Math.tan(half), Math.tan(half) * Math.min(aspect, 1));
  const distance = (radius / Math.sin(Math.atan(fit))) * 0.92;
  const d = [0.42, 0.75, 1.0];
  const len = Math.hypot(...d);
  return { eye: target.map((t, i) => t + (distance * d[i]) / len), target, up: [0, 1, 0], fovDegrees };
}

/** The camera a file's provenance names ({eye, target, up, fov_degrees}), or null. */
export function provenanceCamera(provenance) {
  const c = provenance?.camera;
  const vec = (v) => Array.isArray(v) && v.length === 3 && v.every(Number.isFinite);
  if (!c || !vec(c.eye) || !vec(c.target) || !vec(c.up) || !Number.isFinite(c.fov_degrees)) return null;
  return { eye: c.eye, target: c.target, up: c.up, fovDegrees: c.fov_degrees };
}
