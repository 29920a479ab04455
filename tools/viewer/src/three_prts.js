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
import * as THREE from "three";

const MAX_VERTEX_ATTRIBUTES = 16;

/** The band count the shader can hold for `channels` transfer channels (lmax at most `lmax`),
 * beside the position and, when `textured`, the texture coordinate. */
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
    const textured = info.materials !== null && info.materials !== undefined;
    this.lmax = shownLmax(lmax, channels, textured);
    this.coeffs = (this.lmax + 1) ** 2;
    this.groups = Math.ceil(this.coeffs / 4);
    // The light's uniforms, one set shared by every material.
    this.uniforms = {
      uWeights: { value: Array.from({ length: 3 * this.groups }, () => new THREE.Vector4()) },
      uBias: { value: new THREE.Vector3() },
      uExposure: { value: 1 },
    };
    this.white = new THREE.DataTexture(new Uint8Array([255, 255, 255, 255]), 1, 1);
    this.white.needsUpdate = true;
    const shading = (base, map) =>
      new THREE.ShaderMaterial({
        glslVersion: THREE.GLSL3,
        uniforms: { ...this.uniforms, uBase: { value: new THREE.Color(...base) }, uMap: { value: map } },
        vertexShader: vertexShader(this.groups, channels, textured),
        fragmentShader: FRAGMENT,
      });
    this.textures = [];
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
    this.vertexCount = 0;
    this.triangleCount = 0;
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
    const mesh = new THREE.Mesh(geometry, cluster.uv ? this.materials : this.materials[0]);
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
  }

  set exposure(e) {
    this.uniforms.uExposure.value = e;
  }

  dispose() {
    for (const child of this.children) child.geometry.dispose();
    for (const m of this.materials) m.dispose();
    for (const t of this.textures) t.dispose();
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
