// What the viewer's tests share: the C++ tools (PRTBAKE, PRTS; by default this checkout's
// build/bin), bakes made once per process, and the CRC repair that lets an edit reach the checks
// behind the CRCs (a port of tests/prts_repair.h).
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { createRequire } from "node:module";
import { fileURLToPath } from "node:url";
import { inflateSync } from "node:zlib";
import { crc32c } from "../src/crc32c.js";

const repo = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../../..");
export const PRTBAKE = process.env.PRTBAKE ?? path.join(repo, "build/bin/prtbake");
export const PRTS = process.env.PRTS ?? path.join(repo, "build/bin/prts");
export const DATA = path.join(repo, "tests/data");

/** Debian's chromium (CHROMIUM, default /usr/bin/chromium) under puppeteer-core, headless, WebGL on
 * SwiftShader. */
export function launchChromium() {
  const puppeteer = createRequire(import.meta.url)("puppeteer-core");
  return puppeteer.launch({
    executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
    headless: true,
    args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox", "--disable-dev-shm-usage"],
  });
}

export function scratch() {
  const dir = mkdtempSync(path.join(tmpdir(), "prts-viewer-test-"));
  if (!process.env.PRTS_KEEP_TEST_FILES) process.on("exit", () => rmSync(dir, { recursive: true, force: true }));
  return dir;
}

/** Bakes with prtbake (args after the input) into dir/name.prts and returns its bytes. */
export function bake(dir, name, args) {
  const out = path.join(dir, `${name}.prts`);
  execFileSync(PRTBAKE, [...args, "--quiet", "-o", out], { stdio: ["ignore", "ignore", "inherit"] });
  return { path: out, bytes: new Uint8Array(readFileSync(out)) };
}

// The files the tests read: grey and refined in several clusters, RGB at lmax 2 in one, and the
// bunny on its ground.
export const BAKES = {
  grey: ["builtin:box-on-plane", "--rays", "32", "--budget", "3000", "--cluster-vertices", "300"],
  rgb: ["builtin:sphere-on-plane", "--rays", "32", "--albedo", "0.9,0.3,0.2", "--lmax", "2"],
  rgbClusters: ["builtin:sphere-on-plane", "--rays", "16", "--albedo", "0.2,0.5,0.9", "--budget", "4000", "--cluster-vertices", "500", "--sh-bits", "8"],
  bunny: [path.join(DATA, "bunny.obj"), "--ground", "--rays", "64", "--budget", "12000"],
  glossy: ["builtin:box-on-plane", "--rays", "32", "--budget", "3000", "--cluster-vertices", "300", "--brdf", "ggx:0.5", "--specular", "0.9,0.5,0.1"],
  // Per-channel matrices (GLOS version 2): the room's coloured walls bounce light onto glossy surfaces.
  glossyBounced: ["builtin:room", "--rays", "32", "--budget", "1500", "--cluster-vertices", "300", "--brdf", "phong:12", "--bounces", "1", "--cpca-error", "0.05"],
  // A lightmap (LMAP, TILE): RGB at lmax 2, 100 x 100 texels in tiles of 64, three of them cut short.
  texels: ["builtin:box-on-plane", "--rays", "32", "--texels", "100", "--lmax", "2", "--albedo", "0.9,0.5,0.2"],
};

/** A seeded generator of numbers in [0, 1) (a linear congruential one: the same cases every run). */
export function seededRandom(seed) {
  return () => (seed = (seed * 1103515245 + 12345) % 2 ** 31) / 2 ** 31;
}

const view = (b) => new DataView(b.buffer, b.byteOffset, b.byteLength);
export const load32 = (b, at) => view(b).getUint32(at, true);
export const load64 = (b, at) => Number(view(b).getBigUint64(at, true));
export const store32 = (b, at, v) => view(b).setUint32(at, v >>> 0, true);
export const store64 = (b, at, v) => view(b).setBigUint64(at, BigInt(v), true);
/** Byte offset of directory entry i. */
export const entry = (i) => 48 + 32 + 32 * i;

/** Recomputes every CRC of an edited image, trusting none of its fields. */
export function repairCrcs(b) {
  if (b.length < 48) return b;
  const chunks = load32(b, 32);
  const dir = 48;
  const dirPayload = dir + 32;
  if (b.length >= dirPayload) {
    const dirSize = load64(b, dir + 16);
    const listed = Math.min(chunks, Math.floor(dirSize / 32));
    for (let i = 0; i < listed && dirPayload + (i + 1) * 32 <= b.length; ++i) {
      const e = dirPayload + 32 * i;
      const offset = load64(b, e + 16);
      const size = load64(b, e + 24);
      if (offset > b.length || b.length - offset < 32 || size > b.length - offset - 32) continue;
      const crc = crc32c(b.subarray(offset + 32, offset + 32 + size));
      store32(b, e + 12, crc);
      store32(b, offset + 12, crc);
      store32(b, offset + 28, crc32c(b.subarray(offset, offset + 28)));
    }
    if (dirSize <= b.length - dirPayload && dirSize === chunks * 32) store32(b, dir + 12, crc32c(b.subarray(dirPayload, dirPayload + dirSize)));
    store32(b, dir + 28, crc32c(b.subarray(dir, dir + 28)));
  }
  store32(b, 44, crc32c(b.subarray(0, 44)));
  return b;
}

/** The image with the payload of directory entry `chunk` replaced, the chunks behind moved and
 * every CRC repaired (the writer's layout assumed). */
export function replacePayload(b, chunk, payload) {
  const align = (n) => Math.ceil(n / 16) * 16;
  const e = entry(chunk);
  const offset = load64(b, e + 16);
  const size = load64(b, e + 24);
  const oldEnd = offset + 32 + align(size);
  const newEnd = offset + 32 + align(payload.length);
  const out = new Uint8Array(b.length - oldEnd + newEnd);
  out.set(b.subarray(0, offset + 32));
  out.set(payload, offset + 32);
  out.set(b.subarray(oldEnd), newEnd);
  const chunks = load32(b, 32);
  for (let i = 0; i < chunks; ++i) {
    const at = load64(out, entry(i) + 16);
    if (at >= oldEnd) store64(out, entry(i) + 16, at - oldEnd + newEnd);
  }
  store64(out, e + 24, payload.length);
  store64(out, offset + 16, payload.length);
  store64(out, 16, out.length);
  return repairCrcs(out);
}

/** The payload with count `which` of its Draco connectivity head set to `value` (see
 * tests/prts_repair.h: faces, points; or edgebreaker's vertices, faces, attribute data, symbols,
 * splits). */
export function rewriteDracoCount(payload, which, value) {
  const edgebreaker = payload[8] === 1;
  let at = 11 + (edgebreaker ? 1 : 0);
  const skip = (field) => {
    if (edgebreaker && field === 2) return at + 1;
    let end = at;
    while (end < payload.length && payload[end] & 0x80) ++end;
    return end + 1;
  };
  for (let i = 0; i < which; ++i) at = skip(i);
  const end = skip(which);
  const encoded = [];
  if (edgebreaker && which === 2) encoded.push(value & 0xff);
  else
    do {
      encoded.push((value & 0x7f) | (value > 0x7f ? 0x80 : 0));
      value = Math.floor(value / 128);
    } while (value);
  return Uint8Array.from([...payload.subarray(0, at), ...encoded, ...payload.subarray(end)]);
}

/** An 8-bit RGB or RGBA, non-interlaced PNG (what prts render writes) as { width, height, rgba }. */
export function readPng(file) {
  const b = readFileSync(file);
  let at = 8;
  let width = 0;
  let height = 0;
  let channels = 0;
  const idat = [];
  while (at < b.length) {
    const n = b.readUInt32BE(at);
    const type = b.toString("latin1", at + 4, at + 8);
    const data = b.subarray(at + 8, at + 8 + n);
    if (type === "IHDR") {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0 || ![2, 6].includes(data[9])) throw new Error(`${file}: not an 8-bit RGB(A) PNG`);
      channels = data[9] === 2 ? 3 : 4;
    } else if (type === "IDAT") idat.push(data);
    at += 12 + n;
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const out = new Uint8Array(width * height * 4);
  let prev = new Uint8Array(stride);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const cur = new Uint8Array(stride);
    for (let i = 0; i < stride; ++i) {
      const a = i >= channels ? cur[i - channels] : 0;
      const up = prev[i];
      const c = i >= channels ? prev[i - channels] : 0;
      const p = a + up - c;
      const pa = Math.abs(p - a);
      const pb = Math.abs(p - up);
      const pc = Math.abs(p - c);
      const predictor = [0, a, up, (a + up) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? up : c][filter];
      cur[i] = (line[i] + predictor) & 0xff;
    }
    for (let x = 0; x < width; ++x)
      for (let k = 0; k < 4; ++k) out[4 * (y * width + x) + k] = k < channels ? cur[x * channels + k] : 255;
    prev = cur;
  }
  return { width, height, rgba: out };
}
