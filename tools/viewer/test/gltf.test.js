// The glb prts export writes, loaded by a real client: three.js's GLTFLoader in Debian's chromium,
// through the tested example (examples/gltf.js), drawn at the camera, light and exposure prts
// render uses, and compared with prts render's picture region by region. The plain and the
// quantized glb must both look right (a quantized glb once drew 32767 times too small).
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { createReadStream, statSync, writeFileSync } from "node:fs";
import { createServer } from "node:http";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { DATA, PRTS, bake, launchChromium, readPng, scratch } from "./helpers.js";

const viewer = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..");
const dir = scratch();
const W = 320;
const H = 240;
const CAMERA = "5.5,9.5,15,0,4.6,0,0,1,0,40";
const BOXES_CAMERA = "2.2,0.8,2.6,0.35,0.45,0,0,1,0,40"; // below the top: faces seen square on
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
  browser = await launchChromium();
});
after(async () => {
  await browser?.close();
  server.close();
});

// The example's picture of `glb`, as RGBA bytes.
async function drawn(glb, camera) {
  const page = await browser.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  page.on("console", (m) => m.type() === "error" && errors.push(m.text()));
  const url = `http://127.0.0.1:${server.address().port}/examples/gltf.html?file=/files/${glb}&size=${W}x${H}&camera=${camera}&exposure=${EXPOSURE}`;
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
function compare(ours, theirs, what, tolerance = 3) {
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
    assert.ok(Math.abs(a - b) < tolerance, `${what}, cell ${c}: three.js ${a.toFixed(1)}, prts render ${b.toFixed(1)}`);
  }
  assert.ok(cells >= 12, `${what}: ${cells} cells compared`);
}

// Exports `file` plain and quantized, draws both and compares each with prts render's picture.
async function exportsDrawAsRendered(name, file, camera, tolerance) {
  execFileSync(PRTS, ["export", file, "-o", path.join(dir, `${name}.glb`)]);
  execFileSync(PRTS, ["export", file, "-o", path.join(dir, `${name}-quantized.glb`), "--quantize"]);
  const reference = path.join(dir, `${name}-render.png`);
  execFileSync(PRTS, ["render", file, "-o", reference, "--size", `${W}x${H}`, "--camera", camera, "--exposure", String(EXPOSURE), "--samples", "1", "--quiet"]);
  const theirs = readPng(reference);
  for (const glb of [`${name}.glb`, `${name}-quantized.glb`]) compare(await drawn(glb, camera), theirs, glb, tolerance);
}

test("the plain and the quantized glb draw in three.js as prts render draws the file", async () => {
  const bunny = bake(dir, "bunny", [path.join(DATA, "bunny.obj"), "--rays", "64", "--budget", "8000", "--env", path.join(DATA, "studio.exr")]);
  await exportsDrawAsRendered("bunny", bunny.path, CAMERA, 3);
});

// A bake that kept its textures: the glb's materials (a checker image repeated across the faces,
// a plain orange) multiply the lighting in three.js as they do in prts render. The checks are a few
// pixels wide here, where the two renderers filter the image differently: the cells' means agree
// to a little less.
test("a textured bake's glb draws its materials as prts render does", async () => {
  const boxes = bake(dir, "boxes", [path.join(DATA, "textured-boxes.glb"), "--keep-textures", "--ground", "--rays", "64", "--budget", "6000", "--env", path.join(DATA, "studio.exr")]);
  await exportsDrawAsRendered("boxes", boxes.path, BOXES_CAMERA, 6);
});

// A texel bake: the glb's lightmap textures (TEXCOORD_1, 8-bit per coefficient on fitted ranges)
// relit per pixel by the example's shader, against prts render's bilinear lightmap, at the box's
// foot where its contact shadows are.
test("a texel bake's glb draws its lightmap as prts render does", async () => {
  const box = bake(dir, "texels", ["builtin:box-on-plane", "--rays", "64", "--texels", "256", "--env", path.join(DATA, "studio.exr")]);
  await exportsDrawAsRendered("texels", box.path, "1.2,0.8,1.4,0.2,0.1,0.2,0,1,0,40", 3);
});
