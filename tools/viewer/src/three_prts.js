// A three.js object for a .prts bake: one mesh per cluster, relit in the vertex shader.
//
// Exit radiance per channel c is L_c = sum_k l_ck t_k (FORMAT.md), and the file stores
// t_k = min_k + q_k step_k with integer codes q. So
//   L_c = sum_k l_ck min_k + sum_k (l_ck step_k) q_k = bias_c + sum_k w_ck q_k,
// and the GPU needs only the raw 16-bit codes as vertex attributes (2 bytes per coefficient, no
// dequantized copy) and, per light, the weights w and the bias as uniforms: turning the light
// costs one uniform upload, not a pass over the vertices. Codes go in vec4 attributes, four
// coefficients each; WebGL 2 guarantees 16 attributes, one of which is the position, so a file
// with more coefficients than fit is shown up to the highest band that does.
import * as THREE from "three";

const MAX_TRANSFER_ATTRIBUTES = 15;

/** The band count the shader can hold for `channels` transfer channels (lmax at most `lmax`). */
export function shownLmax(lmax, channels) {
  let l = lmax;
  while (l > 0 && channels * Math.ceil((l + 1) ** 2 / 4) > MAX_TRANSFER_ATTRIBUTES) --l;
  return l;
}

// The Narkowicz ACES fit and the sRGB curve, as `prts render` tone-maps.
const FRAGMENT = /* glsl */ `
precision highp float;
in vec3 vRadiance;
uniform float uExposure;
out vec4 colour;
vec3 filmic(vec3 x) {
  x = max(x, 0.0);
  return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}
vec3 srgb(vec3 c) {
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}
void main() { colour = vec4(srgb(filmic(vRadiance * uExposure)), 1.0); }`;

function vertexShader(groups, channels) {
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
void main() {
  vec3 r;
${sum}  vRadiance = r;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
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
  constructor(info) {
    super();
    this.info = info;
    const { lmax, channels } = info.meta;
    this.lmax = shownLmax(lmax, channels);
    this.coeffs = (this.lmax + 1) ** 2;
    this.groups = Math.ceil(this.coeffs / 4);
    this.material = new THREE.ShaderMaterial({
      glslVersion: THREE.GLSL3,
      uniforms: {
        uWeights: { value: Array.from({ length: 3 * this.groups }, () => new THREE.Vector4()) },
        uBias: { value: new THREE.Vector3() },
        uExposure: { value: 1 },
      },
      vertexShader: vertexShader(this.groups, channels),
      fragmentShader: FRAGMENT,
    });
    this.wireMaterial = new THREE.MeshBasicMaterial({
      color: 0x000000,
      wireframe: true,
      transparent: true,
      opacity: 0.35,
      depthFunc: THREE.LessEqualDepth,
    });
    this.wires = [];
    this.vertexCount = 0;
    this.triangleCount = 0;
  }

  /** Adds one decoded cluster (decodeCluster's result) as a mesh. */
  addCluster(cluster) {
    const { channels, stride, coeffs } = this.info.meta;
    const n = cluster.vertexCount;
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(cluster.positions, 3));
    geometry.setIndex(new THREE.BufferAttribute(cluster.triangles, 1));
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
    geometry.boundingBox = new THREE.Box3(
      new THREE.Vector3(...this.info.clusters[cluster.index].boundsLo),
      new THREE.Vector3(...this.info.clusters[cluster.index].boundsHi),
    );
    geometry.boundingSphere = geometry.boundingBox.getBoundingSphere(new THREE.Sphere());
    const mesh = new THREE.Mesh(geometry, this.material);
    mesh.name = `cluster ${cluster.index}`;
    const wire = new THREE.Mesh(geometry, this.wireMaterial);
    wire.visible = this.wireframe ?? false;
    wire.renderOrder = 1;
    this.wires.push(wire);
    this.add(mesh, wire);
    this.vertexCount += n;
    this.triangleCount += cluster.triangles.length / 3;
    return mesh;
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
    const weights = this.material.uniforms.uWeights.value;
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
    this.material.uniforms.uBias.value.fromArray(bias);
  }

  set exposure(e) {
    this.material.uniforms.uExposure.value = e;
  }

  dispose() {
    for (const child of this.children) child.geometry.dispose();
    this.material.dispose();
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
