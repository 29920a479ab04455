// The web viewer against the C++ loader on the same files, in one run (results: docs/BENCHMARKS.md).
//
//   node bench/viewer_bench.mjs FILE.prts... [--json]
//
// Per file:
//  - C++: `prtbench stream FILE` (PrtsStreamReader fed 64 KB slices; decoded on the feeding thread,
//    as the page decodes, and on one worker);
//  - the same JavaScript reader the page uses, in Node.js (V8 and draco3d's WebAssembly, no browser);
//  - the page in Debian's chromium (headless, WebGL on SwiftShader, i.e. drawn by the CPU), served
//    on loopback by tools/viewer/server/serve.js: time from the response to the first cluster
//    decoded and drawn, decode throughput (the reader's time alone, MB/s of file and vertices/s),
//    the whole load, and the time per frame at 960 x 720 with the light turning every frame.
import { execFileSync } from "node:child_process";
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..");
const viewer = path.join(repo, "tools/viewer");
const { PrtsStreamReader, decodeCluster } = await import(path.join(viewer, "src/prts.js"));
const { loadDracoDecoderNode } = await import(path.join(viewer, "src/draco.js"));
const { startServer } = await import(path.join(viewer, "server/serve.js"));
const puppeteer = createRequire(path.join(viewer, "package.json"))("puppeteer-core");

const args = process.argv.slice(2);
const json = args.includes("--json");
const files = args.filter((a) => a !== "--json");
if (!files.length || args.includes("--help")) {
  console.log("usage: node bench/viewer_bench.mjs FILE.prts... [--json]");
  process.exit(files.length ? 0 : 2);
}
const prts = process.env.PRTS ?? path.join(repo, "build/bin/prts");
const prtbench = process.env.PRTBENCH ?? path.join(repo, "build/bin/prtbench");

async function nodeReader(bytes) {
  let best = null;
  for (let rep = 0; rep < 3; ++rep) {
    const draco = await loadDracoDecoderNode({ maxHeapBytes: 1 << 30 });
    const reader = new PrtsStreamReader();
    const start = performance.now();
    let first = null;
    let vertices = 0;
    for (let at = 0; at < bytes.length; at += 65536)
      for (const { index, payload } of reader.push(bytes.subarray(at, at + 65536))) {
        vertices += decodeCluster(draco, reader.info, index, payload).vertexCount;
        first ??= performance.now() - start;
      }
    reader.finish();
    const total = performance.now() - start;
    if (!best || total < best.total) best = { first, total, vertices };
  }
  return best;
}

const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  headless: true,
  args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox", "--disable-dev-shm-usage"],
});
const results = [];
for (const file of files) {
  const bytes = new Uint8Array(readFileSync(file));
  const cpp = JSON.parse(execFileSync(prtbench, ["stream", file, "--json"]));
  const js = await nodeReader(bytes);
  const server = await startServer({ file, port: 0, host: "127.0.0.1", prts, envs: [], throttle: 0 });
  const page = await browser.newPage();
  await page.setViewport({ width: 980, height: 740 });
  await page.goto(`http://127.0.0.1:${server.address().port}/?size=960x720&panel=0`);
  await page.waitForFunction(() => window.prtsViewer?.state !== "loading", { timeout: 600000, polling: 200 });
  const r = await page.evaluate(() => ({ ...window.prtsViewer, frameMs: window.prtsViewer.measureFrames(20) }));
  await page.close();
  server.close();
  if (r.state !== "ready") throw new Error(`${file}: ${r.error}`);
  const mb = bytes.length / 1e6;
  results.push({
    file,
    bytes: bytes.length,
    vertices: r.vertices,
    clusters: r.clusters,
    cpp_inline: cpp.runs[0],
    cpp_one_worker: cpp.runs[1],
    node: { first_cluster_ms: js.first, total_ms: js.total, mb_per_s: mb / (js.total / 1e3), vertices_per_s: js.vertices / (js.total / 1e3) },
    chromium: {
      first_cluster_decoded_ms: r.firstClusterDecodedMs - r.responseMs,
      first_cluster_drawn_ms: r.firstClusterDrawnMs - r.responseMs,
      load_ms: r.loadedMs - r.responseMs,
      decode_ms: r.decodeMs,
      upload_ms: r.uploadMs,
      decode_mb_per_s: mb / (r.decodeMs / 1e3),
      decode_vertices_per_s: r.vertices / (r.decodeMs / 1e3),
      frame_ms: r.frameMs,
    },
  });
}
await browser.close();

if (json) console.log(JSON.stringify(results, null, 2));
else
  for (const x of results) {
    const c = x.chromium;
    console.log(`${x.file}: ${(x.bytes / 1e6).toFixed(2)} MB, ${x.vertices.toLocaleString()} vertices, ${x.clusters} clusters`);
    console.log(`  C++ PrtsStreamReader, feeding thread: first cluster ${(1e3 * x.cpp_inline.first_cluster_s).toFixed(1)} ms, ${x.cpp_inline.mb_per_s.toFixed(1)} MB/s, ${(x.cpp_inline.vertices_per_s / 1e6).toFixed(2)} Mvertices/s`);
    console.log(`  C++ PrtsStreamReader, one worker  : first cluster ${(1e3 * x.cpp_one_worker.first_cluster_s).toFixed(1)} ms, ${x.cpp_one_worker.mb_per_s.toFixed(1)} MB/s, ${(x.cpp_one_worker.vertices_per_s / 1e6).toFixed(2)} Mvertices/s`);
    console.log(`  JS reader in Node.js              : first cluster ${x.node.first_cluster_ms.toFixed(1)} ms, ${x.node.mb_per_s.toFixed(1)} MB/s, ${(x.node.vertices_per_s / 1e6).toFixed(2)} Mvertices/s (${(x.node.vertices_per_s / x.cpp_inline.vertices_per_s).toFixed(2)}x C++)`);
    console.log(`  page in chromium                  : first cluster decoded ${c.first_cluster_decoded_ms.toFixed(0)} ms and drawn ${c.first_cluster_drawn_ms.toFixed(0)} ms after the response; decode ${c.decode_mb_per_s.toFixed(1)} MB/s, ${(c.decode_vertices_per_s / 1e6).toFixed(2)} Mvertices/s (${(c.decode_vertices_per_s / x.cpp_inline.vertices_per_s).toFixed(2)}x C++); upload ${c.upload_ms.toFixed(0)} ms; whole load ${c.load_ms.toFixed(0)} ms; ${c.frame_ms.toFixed(1)} ms per frame`);
  }
