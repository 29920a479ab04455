// The glb prts export writes, loaded by a real client: three.js's GLTFLoader in Debian's chromium,
// through the tested example (examples/gltf.js), drawn at the camera, light and exposure prts
// render uses, and compared with prts render's picture region by region. The plain and the
// quantized glb must both look right (a quantized glb once drew 32767 times too small).
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { createReadStream, statSync, writeFileSync } from "node:fs";
import { createServer } from "node:http";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { DATA, PRTS, bake, readPng, scratch } from "./helpers.js";

const puppeteer = createRequire(import.meta.url)("puppeteer-core");
const viewer = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..");
const dir = scratch();
const W = 320;
const H = 240;
const CAMERA = "5.5,9.5,15,0,4.6,0,0,1,0,40";
const EXPOSURE = 0.2; // below the tone curve's shoulder, so that shading differences show

// The example, three and the glbs, from one folder each; nothing else.
const roots = {
  "/examples/": path.join(viewer, "examples"),
  "/three/build/": path.join(viewer, "node_modules/three/build"),
  "/three/jsm/": path.join(viewer, "node_modules/three/examples/jsm"),
  "/files/": dir,
};
const server = createServer((req, res) => {
  const p = decodeURIComponent(req.url.split("?")[0]);
  if (p === "/favicon.ico") {
    res.writeHead(204);
    return res.end();
  }
  const root = Object.keys(roots).find((r) => p.startsWith(r));
  const file = root && !p.includes("..") ? path.join(roots[root], p.slice(root.length)) : null;
  if (!file || !statSync(file, { throwIfNoEntry: false })?.isFile()) {
    res.writeHead(404);
    return res.end();
  }
  const type = { ".html": "text/html", ".js": "text/javascript" }[path.extname(file)] ?? "application/octet-stream";
  res.writeHead(200, { "Content-Type": type });
  createReadStream(file).pipe(res);
});
let browser;
before(async () => {
  await new Promise((resolve) => server.listen(0, "127.0.0.1", resolve));
  browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
    headless: true,
    args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox", "--disable-dev-shm-usage"],
  });
});
after(async () => {
  await browser?.close();
  server.close();
});

// The example's picture of `glb`, as RGBA bytes.
async function drawn(glb) {
  const page = await browser.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  page.on("console", (m) => m.type() === "error" && errors.push(m.text()));
  const url = `http://127.0.0.1:${server.address().port}/examples/gltf.html?file=/files/${glb}&size=${W}x${H}&camera=${CAMERA}&exposure=${EXPOSURE}`;
  await page.goto(url);
  await page.waitForFunction(() => window.rendered === true, { timeout: 60000 }).catch(() => {});
  const png = await page.evaluate(() => document.querySelector("canvas")?.toDataURL("image/png"));
  await page.close();
  assert.deepEqual(errors, [], glb);
  assert.ok(png, `${glb}: the example drew nothing`);
  const file = path.join(dir, `${glb}.png`);
  writeFileSync(file, Buffer.from(png.split(",")[1], "base64"));
  return readPng(file);
}

const luminance = (img, i) => 0.2126 * img.rgba[4 * i] + 0.7152 * img.rgba[4 * i + 1] + 0.0722 * img.rgba[4 * i + 2];

// Mean luminance of each cell of an 8 x 6 grid over the pixels both pictures cover, away from
// silhouettes (two pixels in), where the two renderers' antialiasing differs.
function compare(ours, theirs, what) {
  const lit = (img, i) => img.rgba[4 * i] + img.rgba[4 * i + 1] + img.rgba[4 * i + 2] > 0;
  const sums = [new Float64Array(48), new Float64Array(48)];
  const counts = new Float64Array(48);
  let covered = 0;
  for (let y = 2; y < H - 2; ++y)
    for (let x = 2; x < W - 2; ++x) {
      let inside = true;
      for (let dy = -2; dy <= 2 && inside; ++dy) for (let dx = -2; dx <= 2 && inside; ++dx) inside = lit(ours, (y + dy) * W + x + dx) && lit(theirs, (y + dy) * W + x + dx);
      if (!inside) continue;
      const i = y * W + x, c = Math.floor((6 * y) / H) * 8 + Math.floor((8 * x) / W);
      sums[0][c] += luminance(ours, i);
      sums[1][c] += luminance(theirs, i);
      ++counts[c];
      ++covered;
    }
  assert.ok(covered > 0.2 * W * H, `${what}: the mesh covers ${covered} pixels of both pictures`);
  let cells = 0;
  for (let c = 0; c < 48; ++c) {
    if (counts[c] < 200) continue;
    ++cells;
    const [a, b] = [sums[0][c] / counts[c], sums[1][c] / counts[c]];
    assert.ok(Math.abs(a - b) < 3, `${what}, cell ${c}: three.js ${a.toFixed(1)}, prts render ${b.toFixed(1)}`);
  }
  assert.ok(cells >= 12, `${what}: ${cells} cells compared`);
}

test("the plain and the quantized glb draw in three.js as prts render draws the file", async () => {
  const bunny = bake(dir, "bunny", [path.join(DATA, "bunny.obj"), "--rays", "64", "--budget", "8000", "--env", path.join(DATA, "studio.exr")]);
  execFileSync(PRTS, ["export", bunny.path, "-o", path.join(dir, "plain.glb")]);
  execFileSync(PRTS, ["export", bunny.path, "-o", path.join(dir, "quantized.glb"), "--quantize"]);
  const reference = path.join(dir, "render.png");
  execFileSync(PRTS, ["render", bunny.path, "-o", reference, "--size", `${W}x${H}`, "--camera", CAMERA, "--exposure", String(EXPOSURE), "--samples", "1", "--quiet"]);
  const theirs = readPng(reference);
  for (const glb of ["plain.glb", "quantized.glb"]) compare(await drawn(glb), theirs, glb);
});
