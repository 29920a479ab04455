// The page in a real browser: Debian's chromium (CHROMIUM, default /usr/bin/chromium) driven by
// puppeteer-core, WebGL on SwiftShader. The bunny is drawn (not blank), turning the light changes
// the picture region by region as `prts render --light-rotate` changes its own, a throttled
// download shows its first cluster before the last byte arrives, and damaged files end in a
// message on the page, not a hang.
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { readFileSync, writeFileSync } from "node:fs";
import path from "node:path";
import { startServer } from "../server/serve.js";
import { DATA, PRTS, bake, launchChromium, readPng, scratch } from "./helpers.js";

const dir = scratch();
const W = 480;
const H = 360;
// Several clusters, so that a slow download has something to show early.
const bunny = bake(dir, "bunny", [path.join(DATA, "bunny.obj"), "--ground", "--rays", "64", "--budget", "12000", "--cluster-vertices", "1200"]);

let browser;
const servers = [];
before(async () => {
  browser = await launchChromium();
});
after(async () => {
  await browser?.close();
  for (const s of servers) s.close();
});

async function serve(file, throttle = 0) {
  const s = await startServer({ file, port: 0, host: "127.0.0.1", prts: PRTS, envs: [], throttle });
  servers.push(s);
  return `http://127.0.0.1:${s.address().port}/`;
}

// Opens the page and waits until it has loaded the file or given up on it.
async function open(url, query) {
  const page = await browser.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  await page.setViewport({ width: W + 20, height: H + 20 });
  await page.goto(`${url}?${query}`);
  await page.waitForFunction(() => window.prtsViewer && window.prtsViewer.state !== "loading", { timeout: 120000 });
  return { page, errors };
}

async function pixels(page) {
  const { width, height, rgba } = await page.evaluate(() => window.prtsViewer.readPixels());
  return { width, height, rgba: new Uint8Array(Buffer.from(rgba, "base64")) };
}

// The pixels the mesh covers (the page drew no background: black), two pixels in from its
// silhouette, where antialiasing differs between the two renderers.
function meshInterior(img) {
  const mask = new Uint8Array(img.width * img.height);
  const lit = (i) => img.rgba[4 * i] + img.rgba[4 * i + 1] + img.rgba[4 * i + 2] > 0;
  for (let y = 2; y < img.height - 2; ++y)
    for (let x = 2; x < img.width - 2; ++x) {
      let inside = true;
      for (let dy = -2; dy <= 2 && inside; ++dy) for (let dx = -2; dx <= 2 && inside; ++dx) inside = lit((y + dy) * img.width + x + dx);
      mask[y * img.width + x] = inside;
    }
  return mask;
}

const luminance = (img, i) => 0.2126 * img.rgba[4 * i] + 0.7152 * img.rgba[4 * i + 1] + 0.0722 * img.rgba[4 * i + 2];

// Mean brightness of each cell of an 8 x 6 grid over the pixels in `mask`.
function regions(img, mask) {
  const sums = new Float64Array(48);
  const counts = new Float64Array(48);
  for (let y = 0; y < img.height; ++y)
    for (let x = 0; x < img.width; ++x) {
      const i = y * img.width + x;
      if (!mask[i]) continue;
      const cell = Math.floor((6 * y) / img.height) * 8 + Math.floor((8 * x) / img.width);
      sums[cell] += luminance(img, i);
      ++counts[cell];
    }
  return Array.from(sums, (s, c) => (counts[c] > 400 ? s / counts[c] : null));
}

test("the page draws the bunny: most of the frame covered, shaded, not flat", async () => {
  const url = await serve(bunny.path);
  const { page, errors } = await open(url, `size=${W}x${H}&panel=0&background=0`);
  assert.equal(await page.evaluate(() => window.prtsViewer.state), "ready", await page.evaluate(() => window.prtsViewer.error));
  const img = await pixels(page);
  assert.equal(img.width, W);
  let covered = 0;
  const values = [];
  for (let i = 0; i < W * H; ++i)
    if (img.rgba[4 * i] + img.rgba[4 * i + 1] + img.rgba[4 * i + 2] > 0) {
      ++covered;
      values.push(luminance(img, i));
    }
  const mean = values.reduce((a, b) => a + b, 0) / values.length;
  const sd = Math.sqrt(values.reduce((a, b) => a + (b - mean) ** 2, 0) / values.length);
  assert.ok(covered > 0.2 * W * H && covered < 0.95 * W * H, `covered ${covered}`);
  assert.ok(mean > 60 && mean < 250, `mean ${mean}`);
  assert.ok(sd > 8, `standard deviation ${sd}: a flat picture`);
  const report = await page.evaluate(() => window.prtsViewer);
  assert.equal(report.clustersShown, report.clusters);
  assert.ok(report.clusters > 3);
  // The panel says what the file is, as prts info does.
  const info = JSON.parse(execFileSync(PRTS, ["info", bunny.path, "--json"]));
  const facts = await page.evaluate(() => document.getElementById("facts").textContent);
  assert.ok(facts.includes(info.metadata.vertices.toLocaleString("en-US")), facts);
  assert.ok(facts.includes(String(info.clusters.length)), facts);
  assert.ok(facts.includes(info.metadata.estimator), facts);
  assert.deepEqual(errors, []);
  await page.close();
});

test("the environment behind turns with the light as prts render draws it, and the wireframe draws edges", async () => {
  const url = await serve(bunny.path);
  const exposure = 0.6;
  const { page } = await open(url, `size=${W}x${H}&panel=0&background=0&exposure=${Math.log2(exposure)}`);
  const bare = await pixels(page);
  const behind = new Uint8Array(W * H);
  for (let i = 0; i < W * H; ++i) behind[i] = bare.rgba[4 * i] + bare.rgba[4 * i + 1] + bare.rgba[4 * i + 2] === 0;
  await page.evaluate(() => {
    const box = document.getElementById("background");
    box.checked = true;
    box.dispatchEvent(new Event("change"));
  });
  for (const yaw of [0, 120]) {
    await page.evaluate((y, e) => window.prtsViewer.setLight(y, 0, e), yaw, Math.log2(exposure));
    const ours = regions(await pixels(page), behind);
    const png = path.join(dir, `behind-${yaw}.png`);
    execFileSync(PRTS, ["render", bunny.path, "-o", png, "--size", `${W}x${H}`, "--exposure", String(exposure), "--light-rotate", String(yaw), "--quiet"]);
    const theirs = regions(readPng(png), behind);
    let compared = 0;
    ours.forEach((v, c) => {
      if (v === null) return;
      ++compared;
      assert.ok(Math.abs(v - theirs[c]) < 6, `yaw ${yaw}, cell ${c}: page ${v.toFixed(1)}, prts render ${theirs[c].toFixed(1)}`);
    });
    assert.ok(compared >= 10, `${compared} background cells`);
  }
  // Edges darken the mesh where they run and nowhere brighten it.
  const plain = await pixels(page);
  await page.evaluate(() => {
    const box = document.getElementById("wireframe");
    box.checked = true;
    box.dispatchEvent(new Event("change"));
  });
  const wired = await pixels(page);
  let mesh = 0;
  let darker = 0;
  let brighter = 0;
  for (let i = 0; i < W * H; ++i) {
    if (behind[i]) continue;
    ++mesh;
    const d = luminance(wired, i) - luminance(plain, i);
    darker += d < -15;
    brighter += d > 15;
  }
  assert.ok(darker > 0.05 * mesh, `${darker} of ${mesh} mesh pixels darkened by the wireframe`);
  assert.ok(brighter < 0.001 * mesh, `${brighter} mesh pixels brightened by the wireframe`);
  await page.close();
});

test("turning the light changes the picture as prts render --light-rotate changes its own", async () => {
  const url = await serve(bunny.path);
  const exposure = 0.3; // below the tone curve's shoulder, so that changes show
  const { page } = await open(url, `size=${W}x${H}&panel=0&background=0&exposure=${Math.log2(exposure)}`);
  const ours = {};
  const theirs = {};
  for (const yaw of [0, 120]) {
    await page.evaluate((y, e) => window.prtsViewer.setLight(y, 0, e), yaw, Math.log2(exposure));
    ours[yaw] = await pixels(page);
    const png = path.join(dir, `render-${yaw}.png`);
    execFileSync(PRTS, ["render", bunny.path, "-o", png, "--size", `${W}x${H}`, "--exposure", String(exposure), "--light-rotate", String(yaw), "--quiet"]);
    theirs[yaw] = readPng(png);
  }
  // Compare over the mesh only (the page drew no background), away from its silhouette.
  const mask = meshInterior(ours[0]);
  const r = (img) => regions(img, mask);
  const [o0, o1, t0, t1] = [r(ours[0]), r(ours[120]), r(theirs[0]), r(theirs[120])];
  const cells = o0.map((_, c) => c).filter((c) => o0[c] !== null);
  assert.ok(cells.length >= 15, `${cells.length} cells cover the mesh`);
  // The same picture before and after the turn, cell by cell, to within 3 of 255 grey levels.
  for (const c of cells) {
    assert.ok(Math.abs(o0[c] - t0[c]) < 3, `cell ${c} unturned: page ${o0[c].toFixed(1)}, prts render ${t0[c].toFixed(1)}`);
    assert.ok(Math.abs(o1[c] - t1[c]) < 3, `cell ${c} turned: page ${o1[c].toFixed(1)}, prts render ${t1[c].toFixed(1)}`);
  }
  // And the change itself: where the light moved to and from, the same way in both.
  const ourChange = cells.map((c) => o1[c] - o0[c]);
  const theirChange = cells.map((c) => t1[c] - t0[c]);
  const moved = theirChange.filter((d) => Math.abs(d) > 5).length;
  assert.ok(moved >= 4, `the turn should visibly move the light (${moved} cells changed by more than 5 levels)`);
  theirChange.forEach((d, i) => Math.abs(d) > 5 && assert.equal(Math.sign(ourChange[i]), Math.sign(d), `cell ${cells[i]}: ${ourChange[i]} against ${d}`));
  await page.close();
});

// The page's picture against prts render's, channel by channel, cell by cell over the mesh: each
// channel's cell means within `tolerance` grey levels of that channel.
function assertChannelsAgree(ours, theirs, tolerance, what) {
  const mask = meshInterior(ours);
  let compared = 0;
  for (let channel = 0; channel < 3; ++channel) {
    const one = (img) => ({ ...img, rgba: img.rgba.map((v, i) => (i % 4 === 3 ? 255 : i % 4 === channel ? v : 0)) });
    const weights = [0.2126, 0.7152, 0.0722][channel];
    const [a, b] = [regions(one(ours), mask), regions(one(theirs), mask)];
    a.forEach((v, c) => {
      if (v === null || b[c] === null) return;
      ++compared;
      assert.ok(Math.abs(v - b[c]) / weights < tolerance, `channel ${channel}, cell ${c}: page ${(v / weights).toFixed(1)}, prts render ${(b[c] / weights).toFixed(1)}; ${what}`);
    });
  }
  assert.ok(compared >= 30, `${compared} cells compared`);
}

test("an RGB bake (lmax 2, several clusters) looks as prts render draws it, channel by channel", async () => {
  const rgb = bake(dir, "rgb", ["builtin:sphere-on-plane", "--rays", "32", "--albedo", "0.9,0.3,0.2", "--lmax", "2", "--budget", "6000", "--cluster-vertices", "800"]);
  const exposure = 0.5;
  const { page } = await open(await serve(rgb.path), `size=${W}x${H}&panel=0&background=0&exposure=${Math.log2(exposure)}&yaw=30`);
  const ours = await pixels(page);
  const shown = await page.evaluate(() => JSON.stringify(window.prtsViewer));
  const png = path.join(dir, "rgb.png");
  execFileSync(PRTS, ["render", rgb.path, "-o", png, "--size", `${W}x${H}`, "--exposure", String(exposure), "--light-rotate", "30", "--quiet"]);
  assertChannelsAgree(ours, readPng(png), 4, `the page: ${shown}`);
  await page.close();
});

// A textured bake: the page multiplies each material's colour and image back in, as prts render
// does, channel by channel (the checker's cells are wide enough here that the two renderers'
// filtering of the image hardly differs).
test("a textured bake shows its materials as prts render draws them", async () => {
  const boxes = bake(dir, "boxes", [path.join(DATA, "textured-boxes.glb"), "--keep-textures", "--rays", "32", "--budget", "4000", "--cluster-vertices", "600"]);
  const exposure = 0.5;
  const { page, errors } = await open(await serve(boxes.path), `size=${W}x${H}&panel=0&background=0&exposure=${Math.log2(exposure)}`);
  assert.deepEqual(errors, []);
  const ours = await pixels(page);
  const png = path.join(dir, "boxes.png");
  execFileSync(PRTS, ["render", boxes.path, "-o", png, "--size", `${W}x${H}`, "--exposure", String(exposure), "--quiet"]);
  assertChannelsAgree(ours, readPng(png), 6, "textured boxes");
  await page.close();
});

// One rule for --exposure auto (tools/view/render.h, SurfaceExposure): the surface's 95th
// percentile of luminance. The page, with every cluster in, and prts render give the same number
// for the same file and light.
test("auto exposure is the one prts render chooses for the same file and light", async () => {
  const url = await serve(bunny.path);
  for (const [light, env] of [["file", "file"], ["studio", path.join(DATA, "studio.exr")]]) {
    const { page } = await open(url, `size=${W}x${H}&panel=0&background=0&light=${light}`);
    const shown = await page.evaluate(() => window.prtsViewer.exposure);
    const png = path.join(dir, `auto-${light}.png`);
    const rendered = JSON.parse(execFileSync(PRTS, ["render", bunny.path, "-o", png, "--env", env, "--size", `${W}x${H}`, "--json", "--quiet"]));
    assert.ok(Math.abs(shown / rendered.exposure - 1) < 0.005, `${light}: page ${shown}, prts render ${rendered.exposure}`);
    await page.close();
  }
});

test("on a slow download the first cluster is drawn before the last byte arrives", async () => {
  // About 4 s for the file at this rate; the first cluster's bytes come in the first second.
  const rate = Math.ceil(bunny.bytes.length / 4);
  const url = await serve(bunny.path, rate);
  const { page } = await open(url, `size=${W}x${H}&panel=0`);
  const r = await page.evaluate(() => window.prtsViewer);
  assert.equal(r.state, "ready", r.error);
  assert.ok(r.firstClusterDrawnMs < r.loadedMs - 1000, `first cluster drawn at ${r.firstClusterDrawnMs} ms, file complete at ${r.loadedMs} ms`);
  assert.ok(r.bytesAtFirstCluster < 0.6 * r.fileBytes, `${r.bytesAtFirstCluster} of ${r.fileBytes} bytes in when the first cluster was drawn`);
  await page.close();
});

test("damaged and truncated files end in a message naming the damage", async () => {
  const flipped = bunny.bytes.slice();
  flipped[Math.floor(flipped.length / 2)] ^= 0x10;
  const truncated = bunny.bytes.slice(0, Math.floor(bunny.bytes.length * 0.7));
  const cases = [
    ["flipped.prts", flipped, /chunk 'GEOM' #\d+ at byte \d+: payload CRC mismatch/],
    ["truncated.prts", truncated, /input ended after \d+ bytes of the \d+ the header declares/],
    ["text.prts", new TextEncoder().encode("not a prts file at all, just some text\n".repeat(4)), /not a \.prts file/],
  ];
  for (const [name, bytes, message] of cases) {
    const file = path.join(dir, name);
    writeFileSync(file, bytes);
    const { page } = await open(await serve(file), "panel=1");
    const r = await page.evaluate(() => ({ state: window.prtsViewer.state, error: window.prtsViewer.error, shown: document.getElementById("status").textContent }));
    assert.equal(r.state, "error", name);
    assert.match(r.error, message);
    assert.equal(r.shown, r.error);
    await page.close();
  }
});

// Opens `file` drawn at `exposure` on no background, and checks that it loaded without errors.
async function openLit(file, exposure) {
  const { page, errors } = await open(await serve(file), `size=${W}x${H}&panel=0&background=0&exposure=${Math.log2(exposure)}`);
  assert.equal(await page.evaluate(() => window.prtsViewer.state), "ready", await page.evaluate(() => window.prtsViewer.error));
  assert.deepEqual(errors, []);
  return page;
}

// The page's picture of `file` and prts render's (written to NAME.png) from `eye` towards `target`
// (+y up, vertical field of view `fov` degrees), at `exposure`.
async function bothAt(page, file, name, eye, target, fov, exposure) {
  await page.evaluate((e, t, f) => window.prtsViewer.setCamera(e, t, [0, 1, 0], f), eye, target, fov);
  const ours = await pixels(page);
  const png = path.join(dir, `${name}.png`);
  execFileSync(PRTS, ["render", file, "-o", png, "--size", `${W}x${H}`, "--exposure", String(exposure), "--camera", [...eye, ...target, 0, 1, 0, fov].join(","), "--quiet"]);
  return { ours, theirs: readPng(png) };
}

// A glossy bake that keeps its textures (MATL and GLOS): the checker at metallic 0.5 keeps a base
// colour image of its diffuse part, the orange box is a metal; the page against prts render.
test("a glossy bake with kept textures draws as prts render draws it", async () => {
  const glb = readFileSync(path.join(DATA, "textured-boxes.glb"));
  const jsonBytes = glb.readUInt32LE(12);
  const doc = JSON.parse(glb.subarray(20, 20 + jsonBytes).toString());
  Object.assign(doc.materials[0].pbrMetallicRoughness, { metallicFactor: 0.5, roughnessFactor: 0.4 });
  Object.assign(doc.materials[1].pbrMetallicRoughness, { metallicFactor: 1, roughnessFactor: 0.6 });
  let text = Buffer.from(JSON.stringify(doc));
  text = Buffer.concat([text, Buffer.alloc((4 - (text.length % 4)) % 4, 0x20)]);
  const rest = glb.subarray(20 + jsonBytes);
  const head = Buffer.alloc(20);
  head.writeUInt32LE(0x46546c67, 0), head.writeUInt32LE(2, 4), head.writeUInt32LE(20 + text.length + rest.length, 8);
  head.writeUInt32LE(text.length, 12), head.writeUInt32LE(0x4e4f534a, 16);
  const metal = path.join(dir, "metal.glb");
  writeFileSync(metal, Buffer.concat([head, text, rest]));
  const kept = bake(dir, "glossy-kept", [metal, "--keep-textures", "--brdf", "material", "--ground", "--rays", "64", "--budget", "6000", "--cluster-vertices", "2000"]);
  const page = await openLit(kept.path, 0.8);
  const { ours, theirs } = await bothAt(page, kept.path, "glossy-kept", [2, 1.5, 2.5], [0, 0.3, 0], 40, 0.8);
  assertChannelsAgree(ours, theirs, 6, "glossy with kept textures");
  await page.close();
});

// A bounced glossy bake (per-channel matrices, GLOS version 2): the room's glossy floor and boxes
// mirror its coloured walls; the page against prts render at the room's camera, channel by channel.
test("a bounced glossy bake's per-channel matrices draw as prts render draws them", async () => {
  const room = bake(dir, "glossy-bounced", ["builtin:room", "--rays", "64", "--budget", "4000", "--cluster-vertices", "2000", "--brdf", "ggx:0.5", "--specular", "0.8,0.8,0.8", "--bounces", "1"]);
  const page = await openLit(room.path, 0.8);
  const { ours, theirs } = await bothAt(page, room.path, "glossy-bounced", [0, 1, 0.98], [0, 0.8, -1], 78, 0.8);
  assertChannelsAgree(ours, theirs, 5, "bounced glossy room");
  await page.close();
});

// A glossy bake (GGX): the page's view-dependent picture against prts render's at two cameras, channel
// by channel, and the highlight moves between them the same way in both.
test("a glossy bake's highlights follow the camera as prts render draws them", async () => {
  const glossy = bake(dir, "glossy", ["builtin:sphere-on-plane", "--rays", "64", "--budget", "8000", "--cluster-vertices", "2000", "--brdf", "ggx:0.5", "--specular", "0.7,0.6,0.3"]);
  const page = await openLit(glossy.path, 0.4);
  const cameras = [
    [[2.2, 1.6, 2.6], [0, 0.4, 0]],
    [[-2.8, 1.2, 1.4], [0, 0.4, 0]],
  ];
  const ours = [];
  const theirs = [];
  for (const [i, [eye, target]] of cameras.entries()) {
    const pictures = await bothAt(page, glossy.path, `glossy-${i}`, eye, target, 40, 0.4);
    ours.push(pictures.ours);
    theirs.push(pictures.theirs);
    assertChannelsAgree(ours[i], theirs[i], 5, `glossy, camera ${i}`);
  }
  // The specular part moves: the same surface cells change between the cameras, the same way in both.
  const second = meshInterior(ours[1]);
  const both = meshInterior(ours[0]).map((m, i) => m && second[i]);
  const [o0, o1, t0, t1] = [regions(ours[0], both), regions(ours[1], both), regions(theirs[0], both), regions(theirs[1], both)];
  let moved = 0;
  o0.forEach((v, c) => {
    if (v === null || o1[c] === null) return;
    const theirChange = t1[c] - t0[c];
    if (Math.abs(theirChange) <= 6) return;
    ++moved;
    assert.equal(Math.sign(o1[c] - v), Math.sign(theirChange), `cell ${c}: page ${(o1[c] - v).toFixed(1)}, prts render ${theirChange.toFixed(1)}`);
  });
  assert.ok(moved >= 3, `${moved} cells changed visibly between the cameras`);
  await page.close();
});

// A texel bake (LMAP, TILE): the page relights the lightmap per pixel once its tiles are in; against
// prts render, which samples the same lightmap, at the scene's own camera and a closer one.
test("a texel bake's lightmap draws as prts render draws it", async () => {
  const texels = bake(dir, "texels", ["builtin:box-on-plane", "--rays", "64", "--texels", "256", "--albedo", "0.9,0.6,0.3"]);
  const page = await openLit(texels.path, 0.8);
  for (const [i, [eye, target, fov]] of [
    [[2.4, 1.8, 2.6], [0, 0.2, 0], 40],
    [[0.9, 0.45, 0.9], [0.3, 0.15, 0.3], 35],
  ].entries()) {
    const { ours, theirs } = await bothAt(page, texels.path, `texels-${i}`, eye, target, fov, 0.8);
    assertChannelsAgree(ours, theirs, 6, `texels, view ${i}`);
  }
  await page.close();
});
