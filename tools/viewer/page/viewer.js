// The viewer page: streams /file.prts (or ?file=URL on the same server), shows each cluster as it
// arrives, and relights the bake as the light turns. URL parameters set the starting state (the
// tests use them): light=NAME, yaw, pitch, exposure (a number, or auto), background=0|1,
// wireframe=0|1, panel=0|1, size=WxH (a fixed canvas size).
//
// window.prtsViewer reports what happened, for the tests and for anyone embedding the page:
// state ("loading" | "ready" | "error"), error, timings in ms since navigation, bytes received
// when the first cluster was drawn, decode time, frame time.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { EXRLoader } from "three/addons/loaders/EXRLoader.js";
import { streamPrts, describe, ESTIMATORS, TRANSFER_MODES } from "/src/prts.js";
import { loadDracoDecoder } from "/src/draco.js";
import { rotateLight, rotationYawPitch, evalSh } from "/src/sh.js";
import { PrtsObject, makeBackground, autoCamera, provenanceCamera } from "/src/three_prts.js";

const params = new URLSearchParams(location.search);
const $ = (id) => document.getElementById(id);
const report = (window.prtsViewer = {
  // The canvas as drawn last: { width, height, rgba (base64, top row first) }.
  readPixels() {
    renderer.render(scene, camera);
    const gl = renderer.getContext();
    const { width, height } = gl.canvas;
    const rgba = new Uint8Array(width * height * 4);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, rgba);
    const flipped = new Uint8Array(rgba.length);
    for (let y = 0; y < height; ++y) flipped.set(rgba.subarray((height - 1 - y) * width * 4, (height - y) * width * 4), y * width * 4);
    let text = "";
    for (let i = 0; i < flipped.length; i += 0x8000) text += String.fromCharCode(...flipped.subarray(i, i + 0x8000));
    return { width, height, rgba: btoa(text) };
  },
  // Turns the light (degrees) and sets the exposure (log2 stops, or "auto"), as the controls do.
  setLight(yaw, pitch, exposure = state.exposure) {
    Object.assign(state, { yaw, pitch, exposure: String(exposure) });
    applyLight();
  },
  // Puts the camera at `eye` looking at `target` with `up` (arrays of 3) and the vertical field of
  // view, as prts render --camera EYE,TARGET,UP,FOV does; a glossy bake's highlights follow it.
  setCamera(eye, target, up = [0, 1, 0], fovDegrees = camera.fov) {
    camera.position.fromArray(eye);
    camera.up.fromArray(up);
    camera.fov = fovDegrees;
    camera.updateProjectionMatrix();
    controls.target.fromArray(target);
    controls.update();
    requestRender();
  },
  // Draws `n` frames, each finished on the GPU before the next, turning the light a little each
  // time (so every frame relights); resolves with the mean milliseconds per frame.
  measureFrames(n = 30) {
    const gl = renderer.getContext();
    const pixel = new Uint8Array(4);
    const start = performance.now();
    for (let i = 0; i < n; ++i) {
      state.yaw = (state.yaw + 3) % 180;
      applyLight();
      draw();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    }
    return (performance.now() - start) / n;
  },
  state: "loading",
  error: null,
  clustersShown: 0,
  clusters: 0,
  fileBytes: 0,
  bytesAtFirstCluster: 0,
  firstClusterDrawnMs: null,
  loadedMs: null,
  decodeMs: 0,
  uploadMs: 0,
  responseMs: null,
  firstClusterDecodedMs: null,
  frames: 0,
});

function fail(message) {
  report.state = "error";
  report.error = message;
  const status = $("status");
  status.textContent = message;
  status.classList.add("error");
}

// ---- renderer, camera, background ----------------------------------------------------------

const canvas = $("view");
const fixedSize = /^(\d+)x(\d+)$/.exec(params.get("size") ?? "");
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(fixedSize ? 1 : window.devicePixelRatio);
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(40, 4 / 3, 0.01, 100);
const controls = new OrbitControls(camera, canvas);
const background = makeBackground();
background.visible = false;
scene.add(background);
if (params.get("panel") === "0") $("panel").classList.add("hidden");

let frameWanted = false; // a frame is requested and not yet drawn
function resize() {
  const [w, h] = fixedSize ? [Number(fixedSize[1]), Number(fixedSize[2])] : [innerWidth, innerHeight];
  renderer.setSize(w, h, !fixedSize);
  if (fixedSize) Object.assign(canvas.style, { width: `${w}px`, height: `${h}px` });
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  requestRender();
}
addEventListener("resize", resize);
resize();

// ---- lights ---------------------------------------------------------------------------------

const state = {
  lights: [], // { name, source, lmax, coeffs, map (URL or null) }
  light: null,
  yaw: Number(params.get("yaw") ?? 0),
  pitch: Number(params.get("pitch") ?? 0),
  exposure: params.get("exposure") ?? "auto",
  object: null,
};
const exrLoader = new EXRLoader();
const maps = new Map();

// A stand-in map when a light has none: its SH evaluated on a lat-long grid (blurred, but where
// the light comes from is visible).
function shMap(light) {
  const w = 128;
  const h = 64;
  const count = (light.lmax + 1) ** 2;
  const data = new Float32Array(w * h * 4);
  const y = new Float64Array(count);
  for (let j = 0; j < h; ++j) {
    const theta = (Math.PI * (h - 1 - j + 0.5)) / h; // row 0 at the bottom, as the EXR loader stores it
    for (let i = 0; i < w; ++i) {
      const phi = 2 * Math.PI * ((i + 0.5) / w - 0.5);
      evalSh(light.lmax, Math.sin(theta) * Math.cos(phi), Math.cos(theta), Math.sin(theta) * Math.sin(phi), y);
      for (let c = 0; c < 3; ++c) {
        let s = 0;
        for (let k = 0; k < count; ++k) s += light.coeffs[c * count + k] * y[k];
        data[4 * (j * w + i) + c] = Math.max(0, s);
      }
      data[4 * (j * w + i) + 3] = 1;
    }
  }
  const t = new THREE.DataTexture(data, w, h, THREE.RGBAFormat, THREE.FloatType);
  t.magFilter = t.minFilter = THREE.LinearFilter;
  t.wrapS = THREE.RepeatWrapping;
  t.needsUpdate = true;
  return t;
}

async function mapOf(light) {
  if (!maps.has(light.name)) {
    const load = light.map
      ? exrLoader.loadAsync(light.map).then((t) => {
          t.magFilter = t.minFilter = THREE.LinearFilter;
          t.wrapS = THREE.RepeatWrapping;
          return t;
        })
      : Promise.resolve(shMap(light));
    maps.set(light.name, load.catch(() => shMap(light)));
  }
  return maps.get(light.name);
}

// The server's lights ({ file, lights }), or none when the page is served another way.
async function loadLights() {
  try {
    const r = await fetch("/lights.json");
    if (!r.ok) return { lights: [] };
    const { file, lights } = await r.json();
    return { file, lights: lights.map((l) => ({ ...l, coeffs: Float32Array.from([...l.r, ...l.g, ...l.b]) })) };
  } catch {
    return { lights: [] };
  }
}

function applyLight() {
  const o = state.object;
  if (!o || !state.light) return;
  const turned = rotateLight(state.light, state.yaw, state.pitch);
  o.setLight(turned);
  // The map is looked up along R^T d (R: yaw then pitch), as prts render draws its background.
  background.material.uniforms.uToMap.value.set(...rotationYawPitch(state.yaw, state.pitch)).transpose();
  if (state.exposure === "auto") state.autoExposure ??= autoExposure(o, turned);
  const e = state.exposure === "auto" ? state.autoExposure : 2 ** Number(state.exposure);
  o.exposure = e;
  background.material.uniforms.uExposure.value = e;
  Object.assign(report, { light: state.light.name, yaw: state.yaw, pitch: state.pitch, exposure: e });
  requestRender();
  $("yaw-value").textContent = `${state.yaw}°`;
  $("pitch-value").textContent = `${state.pitch}°`;
  $("exposure-value").textContent = state.exposure === "auto" ? "auto" : `${Number(state.exposure) >= 0 ? "+" : ""}${state.exposure}`;
}

// What --exposure auto means in prts render (tools/view/render.h, SurfaceExposure): the 95th
// percentile of exit radiance luminance over the surface, each vertex standing for a third of its
// triangles' area, mapped to 0.7. Over the clusters shown so far, and once more when the file is
// complete (so that a finished page and prts render agree); a seam vertex in two clusters counts
// once with its two shares of area, as the percentile is over area.
function autoExposure(object, light) {
  const samples = [];
  let total = 0;
  const { stride, coeffs, channels } = object.info.meta;
  const { shMin, shStep } = object.info.quant;
  const count = (light.lmax + 1) ** 2;
  const used = Math.min(count, coeffs);
  for (const cluster of state.decoded) {
    const weight = new Float64Array(cluster.vertexCount);
    const p = cluster.positions;
    const t = cluster.triangles;
    for (let f = 0; f < t.length; f += 3) {
      const [a, b, c] = [3 * t[f], 3 * t[f + 1], 3 * t[f + 2]];
      const u = [p[b] - p[a], p[b + 1] - p[a + 1], p[b + 2] - p[a + 2]];
      const v = [p[c] - p[a], p[c + 1] - p[a + 1], p[c + 2] - p[a + 2]];
      const n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
      const third = Math.hypot(...n) / 6;
      weight[t[f]] += third;
      weight[t[f + 1]] += third;
      weight[t[f + 2]] += third;
      total += 3 * third;
    }
    for (let q = 0; q < cluster.vertexCount; ++q) {
      const rgb = [0, 0, 0];
      for (let c = 0; c < 3; ++c) {
        const ch = channels === 1 ? 0 : c;
        for (let k = 0; k < used; ++k) {
          const r = ch * coeffs + k;
          rgb[c] += light.coeffs[c * count + k] * (shMin[r] + cluster.codes[q * stride + r] * shStep[r]);
        }
      }
      samples.push([0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2], weight[q]]);
    }
  }
  samples.sort((x, y) => x[0] - y[0]);
  let below = 0;
  for (const [l, w] of samples) {
    below += w;
    if (below >= 0.95 * total) return l > 0 ? 0.7 / l : 1;
  }
  return 1;
}

// Lights the mesh at once; the map behind it follows when it has loaded.
async function chooseLight(name) {
  const light = state.lights.find((l) => l.name === name) ?? state.lights[0];
  if (!light) return;
  state.light = light;
  state.autoExposure = undefined; // chosen again for this light
  $("light").value = light.name;
  applyLight();
  const map = await mapOf(light);
  if (state.light !== light) return; // another light was chosen meanwhile
  background.material.uniforms.uMap.value = map;
  background.visible = $("background").checked;
  requestRender();
}

// ---- controls -------------------------------------------------------------------------------

$("yaw").value = state.yaw;
$("pitch").value = state.pitch;
if (state.exposure !== "auto") $("exposure").value = state.exposure;
$("background").checked = params.get("background") !== "0";
$("wireframe").checked = params.get("wireframe") === "1";
$("yaw").addEventListener("input", (e) => ((state.yaw = Number(e.target.value)), applyLight()));
$("pitch").addEventListener("input", (e) => ((state.pitch = Number(e.target.value)), applyLight()));
$("exposure").addEventListener("input", (e) => ((state.exposure = e.target.value), applyLight()));
$("background").addEventListener("change", (e) => {
  background.visible = e.target.checked && !!state.light;
  requestRender();
});
$("wireframe").addEventListener("change", (e) => {
  if (state.object) state.object.showWireframe = e.target.checked;
  requestRender();
});
$("light").addEventListener("change", (e) => chooseLight(e.target.value));
// Shift-drag turns the light; the orbit controls get every other drag.
let drag = null;
canvas.addEventListener(
  "pointerdown",
  (e) => {
    if (!e.shiftKey) return;
    e.stopImmediatePropagation();
    drag = { x: e.clientX, y: e.clientY, yaw: state.yaw, pitch: state.pitch };
    canvas.setPointerCapture(e.pointerId);
  },
  { capture: true },
);
canvas.addEventListener("pointermove", (e) => {
  if (!drag) return;
  state.yaw = Math.round(((((drag.yaw + (e.clientX - drag.x) * 0.5 + 180) % 360) + 360) % 360) - 180);
  state.pitch = Math.round(Math.max(-90, Math.min(90, drag.pitch - (e.clientY - drag.y) * 0.5)));
  $("yaw").value = state.yaw;
  $("pitch").value = state.pitch;
  applyLight();
});
canvas.addEventListener("pointerup", () => (drag = null));

// ---- the file -------------------------------------------------------------------------------

function showFacts(info, bytes) {
  const { meta } = info;
  const { stats, provenance } = describe(info);
  const rows = [
    ["vertices", meta.vertexCount.toLocaleString()],
    ["triangles", meta.triangleCount.toLocaleString()],
    ["clusters", meta.clusterCount.toLocaleString()],
    ["bytes/vertex", (bytes / Math.max(1, meta.vertexCount)).toFixed(1)],
    ["file", `${(bytes / 1e6).toFixed(2)} MB, format ${info.major}.${info.minor}`],
    ["transfer", `${TRANSFER_MODES[meta.transferMode]}, lmax ${meta.lmax}, ${meta.channels === 1 ? "grey" : "RGB"}`],
    ["bounces", String(info.bounces)],
    ["rays", `${meta.rays} above the horizon`],
    ["estimator", ESTIMATORS[meta.estimator]],
    ["budget", meta.budget ? meta.budget.toLocaleString() : "none"],
    ["baked under", info.light ? info.light.source : "not recorded"],
  ];
  if (info.materials) {
    const m = info.materials;
    rows.push(["materials", `${m.materials.length} (${m.images.length} image${m.images.length === 1 ? "" : "s"}): ${m.materials.map((x) => x.name).join(", ")}`]);
  }
  if (info.glossy) {
    const g = info.glossy;
    rows.push(["glossy", `${g.brdf}, transfer matrices in ${g.clusters} CPCA clusters of ${g.basis} basis matrices`]);
  }
  if (provenance.input) rows.push(["input", String(provenance.input)]);
  $("facts").replaceChildren(
    ...rows.flatMap(([k, v]) => {
      const dt = document.createElement("dt");
      dt.textContent = k;
      const dd = document.createElement("dd");
      dd.textContent = v;
      return [dt, dd];
    }),
  );
  $("stats").textContent = Object.keys(stats).length ? JSON.stringify(stats, null, 1) : "none in the file";
}

function frameCamera(info) {
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (const c of info.clusters)
    for (let k = 0; k < 3; ++k) {
      lo[k] = Math.min(lo[k], c.boundsLo[k]);
      hi[k] = Math.max(hi[k], c.boundsHi[k]);
    }
  const cam = provenanceCamera(describe(info).provenance) ?? autoCamera(lo, hi, camera.aspect);
  camera.fov = cam.fovDegrees;
  camera.position.fromArray(cam.eye);
  camera.up.fromArray(cam.up);
  controls.target.fromArray(cam.target);
  const size = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) || 1;
  camera.near = size / 1000;
  camera.far = size * 100;
  camera.updateProjectionMatrix();
  controls.update();
}

async function load() {
  const url = params.get("file") ?? "/file.prts";
  $("title").textContent = decodeURIComponent(url.split("/").pop());
  const [draco, served, response] = await Promise.all([
    (async () => {
      const wasm = await fetch("/draco3d/draco_decoder.wasm").then((r) => r.arrayBuffer());
      return loadDracoDecoder(window.DracoDecoderModule, wasm);
    })(),
    loadLights(),
    fetch(url),
  ]);
  report.responseMs = performance.now();
  if (!response.ok) throw new Error(`${url}: HTTP ${response.status}`);
  const { lights } = served;
  if (served.file && !params.get("file")) $("title").textContent = served.file;
  state.decoded = [];
  const info = await streamPrts(response.body, draco, {
    onInfo(info) {
      report.fileBytes = info.fileSize;
      report.clusters = info.meta.clusterCount;
      showFacts(info, info.fileSize);
      frameCamera(info);
      const gl = renderer.getContext();
      state.object = new PrtsObject(info, { maxVaryingVectors: gl.getParameter(gl.MAX_VARYING_VECTORS) });
      state.object.showWireframe = $("wireframe").checked;
      scene.add(state.object);
      if (info.light) state.lights.push({ name: "file", source: info.light.source, lmax: info.light.lmax, coeffs: info.light.coeffs, map: null });
      for (const l of lights) state.lights.push(l);
      // Without a server's lights or the file's, a white environment of radiance 1 (l_0 = sqrt(4 pi)).
      const white = Math.sqrt(4 * Math.PI);
      if (!state.lights.length) state.lights.push({ name: "white", source: "constant:1", lmax: 0, coeffs: Float32Array.of(white, white, white), map: null });
      // The file's own light draws its named map when the server made one for it.
      const own = state.lights[0]?.name === "file" ? lights.find((l) => l.source === info.light.source) : null;
      if (own) state.lights[0].map = own.map;
      $("light").replaceChildren(
        ...state.lights.map((l) => {
          const o = document.createElement("option");
          o.value = l.name;
          o.textContent = l.name === "file" ? `as baked (${l.source})` : `${l.name} (${l.source})`;
          return o;
        }),
      );
      if (info.meta.lmax !== state.object.lmax)
        $("status").textContent = `showing bands 0-${state.object.lmax} of ${info.meta.lmax} (WebGL attribute limit)`;
      else if (info.glossy && state.object.glossyLmax !== info.meta.lmax)
        $("status").textContent = `showing the specular's bands 0-${state.object.glossyLmax} of ${info.meta.lmax} (WebGL varying limit)`;
    },
    onCluster(cluster, _, { decodeMs }) {
      const t0 = performance.now();
      state.object.addCluster(cluster);
      state.decoded.push(cluster);
      report.decodeMs += decodeMs;
      report.uploadMs += performance.now() - t0;
      report.firstClusterDecodedMs ??= performance.now();
      requestRender();
      if (!state.light) state.lightChosen = chooseLight(params.get("light") ?? "file");
      ++report.clustersShown;
    },
    onProgress(received, total) {
      $("progress").value = total ? received / total : 0;
      $("status").textContent = `${(received / 1e6).toFixed(2)} of ${(total / 1e6).toFixed(2)} MB, ${report.clustersShown} of ${report.clusters} clusters`;
      report.received = received;
    },
  });
  report.loadedMs = performance.now();
  // A texel bake's tiles follow its clusters: now the lightmap takes over from the vertices.
  if (info.lightmap && state.object) state.object.useLightmap(info);
  await state.lightChosen; // "ready" means lit, with its map behind
  await state.object?.ready; // and textured, when the file keeps its textures
  state.autoExposure = undefined; // over the whole file now
  applyLight();
  report.vertices = state.object?.vertexCount ?? 0;
  const n = info.meta.clusterCount;
  $("status").textContent = `${n} cluster${n === 1 ? "" : "s"} in ${(report.loadedMs / 1000).toFixed(2)} s`;
  report.state = "ready";
}

// ---- drawing --------------------------------------------------------------------------------
// Frames are drawn on demand (a cluster arrived, the light or the camera moved), so an idle page
// costs nothing.

function draw() {
  camera.updateMatrixWorld();
  background.material.uniforms.uInverseViewProjection.value
    .multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse)
    .invert();
  renderer.render(scene, camera);
  ++report.frames;
  if (report.clustersShown > 0 && report.firstClusterDrawnMs === null) {
    report.firstClusterDrawnMs = performance.now();
    report.bytesAtFirstCluster = report.received;
  }
}

function requestRender() {
  if (frameWanted) return;
  frameWanted = true;
  requestAnimationFrame(() => {
    frameWanted = false;
    draw();
  });
}
controls.addEventListener("change", requestRender);
requestRender();

load().catch((e) => fail(e.message ?? String(e)));
