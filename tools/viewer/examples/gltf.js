// The smallest three.js integration of a prtbake glb (prts export): GLTFLoader, a shader that dots
// the light with the transfer per vertex (or, for a texel bake, per pixel from its lightmap
// textures), and the light the glb carries. README.md beside this file
// gives the conventions it follows. Query: ?file=URL&size=WxH&camera=EYE,TARGET,UP,FOV&exposure=E
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";

const q = new URLSearchParams(location.search);
const [w, h] = (q.get("size") ?? "640x480").split("x").map(Number);
const gltf = await new GLTFLoader().loadAsync(q.get("file"));
const extras = gltf.parser.json.asset.extras;
const { lmax, r, g, b } = extras.prt_light; // this format's SH, the light that goes with _T*
const channels = extras.prt_channels, groups = Math.ceil((extras.prt_lmax + 1) ** 2 / 4);
const names = channels === 1 ? [""] : ["r", "g", "b"];
// Four coefficients per vec4 attribute, as the glb groups them; the light zero-padded to match.
const padded = (l) => Array.from({ length: 4 * groups }, (_, i) => (i < (lmax + 1) ** 2 ? l[i] : 0));
const light = [r, g, b].flatMap((l) => {
  const p = padded(l);
  return Array.from({ length: groups }, (_, k) => new THREE.Vector4(...p.slice(4 * k, 4 * k + 4)));
});
const attrs = names.flatMap((n) => Array.from({ length: groups }, (_, k) => `_t${n}${k}`));
const sum = (c) => Array.from({ length: groups }, (_, k) => `dot(uLight[${c * groups + k}], _t${names[channels === 1 ? 0 : c]}${k})`).join(" + ");
// A bake that kept its textures (prtbake --keep-textures) left the surface's albedo out of the
// transfer: the glb's material (base colour, times its image at the texture coordinate) multiplies
// the radiance back in. An untextured bake's material is white, so the same shader serves both.
// A texel bake (extras.prt_lightmap): the transfer per pixel from its textures at its TEXCOORD set, each
// byte back to its value as offset + scale * byte/255, the light dotted with it there.
const lightmap = extras.prt_lightmap;
const lightmapTextures = lightmap
  ? await Promise.all(
      lightmap.textures.map(async (i) => {
        const t = await gltf.parser.getDependency("texture", i);
        t.colorSpace = THREE.NoColorSpace; // data, not colour
        t.generateMipmaps = false;
        t.minFilter = THREE.LinearFilter;
        t.needsUpdate = true;
        return t;
      }),
    )
  : [];
const texelSum = (c) =>
  Array.from({ length: groups }, (_, k) => {
    const i = (channels === 1 ? 0 : c) * groups + k;
    return `dot(uLight[${c * groups + k}], uOffset[${i}] + uScale[${i}] * texture(uLightmap${i}, vLightmapUv))`;
  }).join(" + ");
const vec4s = (values) => Array.from({ length: values.length / 4 }, (_, i) => new THREE.Vector4(...values.slice(4 * i, 4 * i + 4)));
const shaded = (original) =>
  new THREE.ShaderMaterial({
    glslVersion: THREE.GLSL3,
    uniforms: {
      ...Object.fromEntries(lightmapTextures.map((t, i) => [`uLightmap${i}`, { value: t }])),
      uOffset: { value: lightmap ? vec4s(lightmap.offset) : [] },
      uScale: { value: lightmap ? vec4s(lightmap.scale) : [] },
      uLight: { value: light },
      uExposure: { value: Number(q.get("exposure") ?? 1) },
      uBase: { value: original.color ?? new THREE.Color(1, 1, 1) }, // linear, as GLTFLoader keeps it
      uMap: { value: original.map }, // sRGB, decoded to linear by the sampler
    },
    defines: { ...(original.map ? { TEXTURED: 1 } : {}), ...(lightmap ? { LIGHTMAP: 1 } : {}) },
    vertexShader: `${attrs.map((a) => `in vec4 ${a};`).join("\n")}
in vec2 lightmapUv;
uniform vec4 uLight[${3 * groups}];
out vec3 vRadiance;
out vec2 vUv;
out vec2 vLightmapUv;
void main() {
  vRadiance = vec3(${sum(0)}, ${sum(1)}, ${sum(2)});
  vUv = uv;
  vLightmapUv = lightmapUv;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
}`,
    // prts render's tone curve: exposure, Narkowicz's ACES fit, sRGB.
    fragmentShader: `precision highp float;
in vec3 vRadiance;
in vec2 vUv;
in vec2 vLightmapUv;
${lightmapTextures.map((_, i) => `uniform sampler2D uLightmap${i};`).join("\n")}
uniform vec4 uOffset[${Math.max(1, lightmapTextures.length)}], uScale[${Math.max(1, lightmapTextures.length)}];
uniform vec4 uLight[${3 * groups}];
uniform float uExposure;
uniform vec3 uBase;
uniform sampler2D uMap;
out vec4 colour;
void main() {
  vec3 albedo = uBase;
#ifdef TEXTURED
  albedo *= texture(uMap, vUv).rgb;
#endif
#ifdef LIGHTMAP
  vec3 radiance = max(vec3(${texelSum(0)}, ${texelSum(1)}, ${texelSum(2)}), 0.0);
#else
  vec3 radiance = vRadiance;
#endif
  vec3 x = max(albedo * radiance * uExposure, 0.0);
  vec3 f = clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
  colour = vec4(mix(12.92 * f, 1.055 * pow(f, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, f)), 1.0);
}`,
  });
gltf.scene.traverse((o) => {
  if (!o.isMesh) return;
  // The lightmap's set (TEXCOORD_0 or _1) arrives as uv or uv1; a name of our own keeps it clear of
  // three.js's declarations.
  const set = lightmap ? o.geometry.getAttribute(lightmap.texcoord === 1 ? "uv1" : "uv") : null;
  o.geometry.setAttribute("lightmapUv", set ?? new THREE.BufferAttribute(new Float32Array(2 * o.geometry.getAttribute("position").count), 2));
  o.material = shaded(o.material);
});
const [ex, ey, ez, tx, ty, tz, ux, uy, uz, fov] = q.get("camera").split(",").map(Number);
const camera = new THREE.PerspectiveCamera(fov, w / h, 0.01, 1e4); // fov is vertical, as prts render's
camera.position.set(ex, ey, ez);
camera.up.set(ux, uy, uz);
camera.lookAt(tx, ty, tz);
const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
renderer.outputColorSpace = THREE.LinearSRGBColorSpace; // the shader encodes sRGB itself
renderer.setPixelRatio(1);
renderer.setSize(w, h);
document.body.append(renderer.domElement);
renderer.render(gltf.scene, camera);
window.rendered = true;
