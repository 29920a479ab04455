// The JavaScript reader against the C++ one on the same files: every vertex `prts export -o X.ply`
// writes (the C++ reader's decode, seam copies welded) is a vertex the JS reader decodes, with the
// same position, normal, albedo and SH coefficients, and the other way round.
import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { readFileSync } from "node:fs";
import path from "node:path";
import { readPrtsFile, dequantizeSh, dequantizeGlossy, matrixFloats, PrtsStreamReader, decodeCluster, coeffCount, PrtsError, streamPrts } from "../src/prts.js";
import { loadDracoDecoderNode } from "../src/draco.js";
import { assembleLightmap } from "../src/lightmap.js";
import { BAKES, DATA, PRTS, bake, scratch, seededRandom } from "./helpers.js";

const draco = await loadDracoDecoderNode();
const dir = scratch();

function readPly(file) {
  const bytes = readFileSync(file);
  const end = bytes.indexOf("end_header\n") + "end_header\n".length;
  const header = bytes.subarray(0, end).toString("latin1").split("\n");
  const vertices = Number(header.find((l) => l.startsWith("element vertex")).split(" ")[2]);
  const faces = Number(header.find((l) => l.startsWith("element face")).split(" ")[2]);
  const names = header.filter((l) => l.startsWith("property float")).map((l) => l.split(" ")[2]);
  const floats = names.length;
  const count = (prefix) => names.filter((n) => new RegExp(`^${prefix}\\d+$`).test(n)).length;
  const sh = names.filter((n) => /^t(_[rgb])?\d+$/.test(n)).length;
  const matrix = count("m");
  const row = 4 * floats + 3;
  const v = new DataView(bytes.buffer, bytes.byteOffset + end);
  const out = [];
  for (let i = 0; i < vertices; ++i) {
    const at = i * row;
    const f = (k) => v.getFloat32(at + (k < 6 ? 4 * k : 4 * k + 3), true);
    out.push({
      position: [f(0), f(1), f(2)],
      normal: [f(3), f(4), f(5)],
      sh: Array.from({ length: sh }, (_, k) => f(6 + k)),
      matrix: Array.from({ length: matrix }, (_, k) => f(6 + sh + k)),
      specular: matrix ? Array.from({ length: 4 }, (_, k) => f(6 + sh + matrix + k)) : [],
    });
  }
  return { vertices: out, faces };
}

// M = mean_c + sum_k w_k basis_ck in single precision, as the C++ loader's CpcaMatrix adds it up.
function cpcaMatrix(info, cluster, weights, v) {
  const g = info.glossy;
  const packed = matrixFloats(g, info.meta);
  const c = cluster[v];
  const out = g.means.slice(c * packed, (c + 1) * packed);
  for (let k = 0; k < g.basis; ++k) {
    const w = weights[v * g.basis + k];
    for (let i = 0; i < packed; ++i) out[i] = Math.fround(out[i] + Math.fround(w * g.bases[(c * g.basis + k) * packed + i]));
  }
  return out;
}

for (const [name, args] of Object.entries(BAKES)) {
  test(`every vertex of the ${name} bake decodes as prts export writes it`, () => {
    const file = bake(dir, name, args);
    const ply = path.join(dir, `${name}.ply`);
    execFileSync(PRTS, ["export", file.path, "-o", ply]);
    const expected = readPly(ply);
    const { info, clusters } = readPrtsFile(file.bytes, draco);
    const { stride } = info.meta;
    const { positionOrigin: o, positionStep: step, shStep } = info.quant;
    assert.equal(expected.vertices[0].sh.length, stride);
    const grid = (p) => p.map((x, k) => Math.round((x - o[k]) / step)).join(",");
    const ours = new Map();
    let triangles = 0;
    for (const c of clusters) {
      const sh = dequantizeSh(info, c);
      const glossy = info.glossy ? dequantizeGlossy(info, c) : null;
      triangles += c.triangles.length / 3;
      for (let v = 0; v < c.vertexCount; ++v) {
        const p = [...c.positions.subarray(3 * v, 3 * v + 3)];
        const key = grid(p);
        if (!ours.has(key)) ours.set(key, []);
        ours.get(key).push({
          position: p,
          normal: [...c.normals.subarray(3 * v, 3 * v + 3)],
          sh: sh.subarray(v * stride, (v + 1) * stride),
          matrix: glossy ? [...cpcaMatrix(info, c.glossyCluster, glossy.weights, v)] : [],
          specular: glossy ? [...glossy.specular.subarray(4 * v, 4 * v + 4)] : [],
          used: false,
        });
      }
    }
    assert.equal(triangles, expected.faces);
    assert.equal(triangles, info.meta.triangleCount);
    let worstSh = 0;
    for (const e of expected.vertices) {
      const candidates = ours.get(grid(e.position));
      assert.ok(candidates, `no decoded vertex at ${e.position}`);
      const close = (c) =>
        c.position.every((x, k) => Math.abs(x - e.position[k]) <= step / 2) &&
        c.normal.every((x, k) => Math.abs(x - e.normal[k]) <= 1e-6) &&
        c.sh.every((x, k) => Math.abs(x - e.sh[k]) <= shStep[k] / 2);
      const match = candidates.filter(close);
      assert.ok(match.length > 0, `vertex at ${e.position}: no decoded copy with its normal and SH`);
      for (const m of match) {
        m.used = true;
        for (let k = 0; k < stride; ++k) worstSh = Math.max(worstSh, Math.abs(m.sh[k] - e.sh[k]));
      }
    }
    // Every decoded vertex is one the C++ reader wrote (seam copies included).
    for (const list of ours.values()) for (const c of list) assert.ok(c.used, `decoded vertex at ${c.position} is not in the export`);
    // Both readers compute min + q * step in single precision: the same bits.
    assert.equal(worstSh, 0);
    // A glossy file's: every vertex's matrix rebuilt from the CPCA and its specular, to the bit.
    assert.equal(expected.vertices[0].matrix.length, info.glossy ? matrixFloats(info.glossy, info.meta) : 0);
    for (const e of expected.vertices) {
      if (!e.matrix.length) break;
      const match = ours.get(grid(e.position)).filter((c) => c.normal.every((x, k) => Math.abs(x - e.normal[k]) <= 1e-6) && c.sh.every((x, k) => x === e.sh[k]));
      assert.ok(match.some((m) => m.matrix.every((x, i) => x === e.matrix[i]) && m.specular.every((x, i) => x === e.specular[i])), `vertex at ${e.position}: no decoded copy with its matrix and specular`);
    }
  });
}

test("a texel bake's lightmap decodes to the bits prts extract --lightmap writes, and streams tile by tile", () => {
  const file = bake(dir, "texels", BAKES.texels);
  const raw = path.join(dir, "texels.raw");
  execFileSync(PRTS, ["extract", file.path, "--lightmap", "-o", raw]);
  const bytes = readFileSync(raw);
  const expected = new Float32Array(bytes.buffer, bytes.byteOffset, bytes.length / 4);
  const { info, clusters } = readPrtsFile(file.bytes, draco);
  assert.equal(info.lightmap.size, 100);
  assert.ok(info.tiles.length >= 1 && info.tiles.length <= 4);
  const map = assembleLightmap(info.lightmap, info.meta.stride, info.tiles);
  assert.equal(map.length, expected.length);
  let differing = 0;
  for (let i = 0; i < map.length; ++i) differing += !Object.is(map[i], expected[i]);
  assert.equal(differing, 0);
  // Every vertex carries its lightmap coordinates, on the 16-bit grid, inside the map.
  for (const c of clusters)
    for (const s of c.lightmapUv) assert.ok(s >= 0 && s <= 1 && Number.isInteger(Math.round(s * 65535)));
  // The stream reader decodes the same tiles as they arrive.
  const reader = new PrtsStreamReader();
  for (let at = 0; at < file.bytes.length; at += 1000) reader.push(file.bytes.subarray(at, at + 1000));
  reader.finish();
  assert.equal(reader.info.tiles.length, info.tiles.length);
  for (let k = 0; k < info.tiles.length; ++k) assert.deepEqual(reader.info.tiles[k].texels, info.tiles[k].texels);
});

const TEXTURED = [path.join(DATA, "textured-boxes.glb"), "--keep-textures", "--ground", "--rays", "16", "--budget", "3000", "--cluster-vertices", "300"];

// The glb prts export writes (the C++ reader's decode, as an independent client reads it): its
// JSON and each accessor's values.
function readGlb(file) {
  const b = readFileSync(file);
  const jsonBytes = b.readUInt32LE(12);
  const gltf = JSON.parse(b.subarray(20, 20 + jsonBytes).toString("utf8"));
  const bin = b.subarray(20 + jsonBytes + 8);
  const view = (i) => gltf.bufferViews[i];
  const accessor = (i) => {
    const a = gltf.accessors[i];
    const v = view(a.bufferView);
    const comps = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 }[a.type];
    const Type = { 5126: Float32Array, 5125: Uint32Array, 5123: Uint16Array }[a.componentType];
    return new Type(bin.buffer.slice(bin.byteOffset + v.byteOffset, bin.byteOffset + v.byteOffset + a.count * comps * Type.BYTES_PER_ELEMENT));
  };
  const image = (i) => {
    const v = view(gltf.images[i].bufferView);
    return new Uint8Array(bin.subarray(v.byteOffset, v.byteOffset + v.byteLength));
  };
  return { gltf, accessor, image };
}

test("a textured bake's materials, images and texture coordinates decode as the C++ reader's", () => {
  const file = bake(dir, "textured", TEXTURED);
  const { info, clusters } = readPrtsFile(file.bytes, draco);
  const cpp = JSON.parse(execFileSync(PRTS, ["info", file.path, "--json"])).materials;
  assert.ok(info.materials, "the MATL chunk");
  assert.deepEqual(
    info.materials.materials.map((m) => [m.name, m.baseColour, m.image < 0 ? null : m.image, m.wrap]),
    cpp.materials.map((m) => [m.name, m.base_colour, m.image, m.wrap]),
  );
  assert.deepEqual(info.materials.materials.map((m) => m.name), ["checker", "orange", "ground"]);
  assert.equal(info.materials.uvBits, cpp.uv_bits);
  const glbPath = path.join(dir, "textured.glb");
  execFileSync(PRTS, ["export", file.path, "-o", glbPath]);
  const glb = readGlb(glbPath);
  assert.equal(info.materials.images.length, 1);
  assert.deepEqual(info.materials.images[0].bytes, glb.image(0), "the image, byte for byte");
  // Every glb vertex with its material (from its primitive) against every decoded vertex.
  const prim = glb.gltf.meshes[0].primitives;
  const positions = glb.accessor(prim[0].attributes.POSITION);
  const uv = glb.accessor(prim[0].attributes.TEXCOORD_0);
  const expected = new Map();
  const key = (p, t, v) => `${p[3 * v]},${p[3 * v + 1]},${p[3 * v + 2]},${t[2 * v]},${t[2 * v + 1]}`;
  for (const pr of prim) for (const v of glb.accessor(pr.indices)) expected.set(key(positions, uv, v), pr.material);
  let decoded = 0;
  for (const c of clusters)
    for (let v = 0; v < c.vertexCount; ++v, ++decoded) {
      const k = key(c.positions, c.uv, v);
      assert.ok(expected.has(k), `cluster ${c.index} vertex ${v}: no vertex of the glb at ${k}`);
      assert.equal(c.material[v], expected.get(k), `cluster ${c.index} vertex ${v}: material`);
    }
  assert.ok(decoded >= expected.size);
});

test("the stream reader fed in slices of any size hands over the same clusters as the whole-file reader", () => {
  for (const [name, args] of [["grey", BAKES.grey], ["textured", TEXTURED], ["glossy", BAKES.glossy]]) streamsAsWhole(bake(dir, name, args));
});

function streamsAsWhole(file) {
  const whole = readPrtsFile(file.bytes, draco);
  const random = seededRandom(7);
  for (const largest of [1, 17, 4096, file.bytes.length]) {
    const reader = new PrtsStreamReader();
    const got = [];
    let held = 0;
    for (let at = 0; at < file.bytes.length; ) {
      const n = Math.max(1, Math.floor(random() * largest));
      const wasReady = reader.info !== null;
      const ready = reader.push(file.bytes.subarray(at, at + n));
      // The prefix is whole when info appears: a textured file's materials are in it.
      if (!wasReady && reader.info) {
        assert.equal(reader.info.materials !== null, whole.info.materials !== null);
        assert.equal(reader.info.glossy !== null, whole.info.glossy !== null);
      }
      for (const { index, payload } of ready) got.push(decodeCluster(draco, reader.info, index, payload));
      held = Math.max(held, reader.pendingLength);
      at += n;
    }
    reader.finish();
    assert.equal(got.length, whole.clusters.length);
    got.forEach((c, i) => {
      assert.equal(c.index, i);
      assert.deepEqual(c.positions, whole.clusters[i].positions);
      assert.deepEqual(c.codes, whole.clusters[i].codes);
      assert.deepEqual(c.triangles, whole.clusters[i].triangles);
      assert.deepEqual(c.uv, whole.clusters[i].uv);
      assert.deepEqual(c.material, whole.clusters[i].material);
      assert.deepEqual(c.weightCodes, whole.clusters[i].weightCodes);
      assert.deepEqual(c.specularCodes, whole.clusters[i].specularCodes);
    });
    // It holds at most the largest chunk plus one slice, never the file.
    const largestChunk = Math.max(...reader.info.chunks.map((e) => 32 + Math.ceil(e.size / 16) * 16), 32 + 32 * reader.info.chunks.length);
    assert.ok(held <= largestChunk + largest, `held ${held} bytes`);
  }
}

test("the file's light, bounces and statistics come through", () => {
  const file = bake(dir, "bounced", ["builtin:box-on-plane", "--rays", "16", "--bounces", "1"]);
  const { info } = readPrtsFile(file.bytes, draco);
  const cpp = JSON.parse(execFileSync(PRTS, ["info", file.path, "--json"]));
  assert.equal(info.bounces, 1);
  assert.equal(info.light.source, "sky");
  assert.equal(info.light.coeffs.length, 3 * coeffCount(info.light.lmax));
  assert.equal(info.meta.vertexCount, cpp.metadata.vertices ?? cpp.metadata.vertex_count);
  assert.ok(JSON.parse(info.stats).triangles > 0);
});

test("a cluster that needs more than the decoder's heap limit is refused, and the heap stays under it", async () => {
  // One cluster of about 58k vertices: Draco needs some 35 MB of heap to decode it.
  const file = bake(dir, "large", [path.join(DATA, "bunny.obj"), "--rays", "16", "--budget", "110000"]);
  const capped = await loadDracoDecoderNode({ maxHeapBytes: 20 << 20 });
  assert.throws(() => readPrtsFile(file.bytes, capped), (e) => e instanceof PrtsError && /'GEOM' #0 .*20 MB heap/.test(e.message));
  // Emscripten grows by up to 20 % past a request it allows, so the bound is 1.2 x the limit.
  assert.ok(capped.HEAPU8.length <= 1.2 * (20 << 20), `heap ${capped.HEAPU8.length}`);
  // The aborted module says so instead of decoding garbage; a fresh one with room decodes the file.
  assert.throws(() => readPrtsFile(file.bytes, capped), /aborted on an earlier stream/);
  const roomy = await loadDracoDecoderNode({ maxHeapBytes: 128 << 20 });
  assert.ok(readPrtsFile(file.bytes, roomy).clusters[0].vertexCount > 50000);
});

test("streamPrts hands over clusters as their chunks arrive, and reports a stalled download", async () => {
  const file = bake(dir, "grey", BAKES.grey);
  const half = Math.floor(file.bytes.length / 2);
  const shown = [];
  // The first half arrives, then nothing more.
  const stalled = new ReadableStream({
    start(controller) {
      controller.enqueue(file.bytes.slice(0, half));
    },
  });
  const start = performance.now();
  await assert.rejects(
    streamPrts(stalled, draco, { onCluster: (c) => shown.push(c.index), stallMs: 300 }),
    (e) => e instanceof PrtsError && new RegExp(`stalled: no bytes for 0.3 s after byte ${half}`).test(e.message),
  );
  assert.ok(performance.now() - start < 5000);
  assert.ok(shown.length > 0, "the clusters inside the first half were handed over");
  assert.ok(shown.length < readPrtsFile(file.bytes, draco).clusters.length);
});
