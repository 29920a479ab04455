// The damaged-file corpus, read by both readers: every prefix of a file, single-bit flips,
// random edits behind repaired CRCs and the targeted edits of tests/format_test.cpp. Each file
// gets the same verdict from the JS reader as from `prts verify`: valid or not, and when not, the
// same place (the part of the message before ": " - "header", "chunk 'GEOM' #2 at byte 1234").
import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdirSync, writeFileSync } from "node:fs";
import path from "node:path";
import { readPrtsFile, streamPrts, PrtsError } from "../src/prts.js";
import { loadDracoDecoderNode } from "../src/draco.js";
import { DATA, PRTS, bake, scratch, entry, load32, load64, store32, store64, repairCrcs, replacePayload, rewriteDracoCount, seededRandom } from "./helpers.js";

let draco = await loadDracoDecoderNode({ maxHeapBytes: 64 << 20 });
const dir = scratch();
// Small, so that every prefix is affordable: two clusters, a STAT and a LGHT chunk.
const small = bake(dir, "small", ["builtin:box-on-plane", "--rays", "16", "--cluster-vertices", "64"]);

function jsVerdict(bytes) {
  try {
    readPrtsFile(bytes, draco);
    return "valid";
  } catch (e) {
    assert.ok(e instanceof PrtsError, `not a PrtsError: ${e.stack}`);
    return e.where;
  }
}

// `prts verify --json` on many files at once: one verdict per file, in order.
function cppVerdicts(files) {
  const out = [];
  for (let i = 0; i < files.length; i += 1500) {
    const batch = files.slice(i, i + 1500);
    let stdout;
    try {
      stdout = execFileSync(PRTS, ["verify", "--json", "--threads", "1", ...batch], { stdio: ["ignore", "pipe", "ignore"], maxBuffer: 1 << 28 });
    } catch (e) {
      stdout = e.stdout;
    }
    let reports = JSON.parse(stdout);
    if (!Array.isArray(reports)) reports = [reports];
    for (const [k, r] of reports.entries()) {
      if (r.valid) out.push("valid");
      else {
        const message = r.error.startsWith(`${batch[k]}: `) ? r.error.slice(batch[k].length + 2) : r.error;
        const cut = message.indexOf(": ");
        out.push(cut < 0 ? message : message.slice(0, cut));
      }
    }
  }
  return out;
}

// `excused(js, cpp)`: a disagreement the caller expects (none by default).
async function compare(name, images, excused = () => false) {
  const folder = path.join(dir, name);
  mkdirSync(folder, { recursive: true });
  const files = images.map((bytes, i) => {
    const f = path.join(folder, `${i}.prts`);
    writeFileSync(f, bytes);
    return f;
  });
  const cpp = cppVerdicts(files);
  const js = [];
  for (const bytes of images) {
    if (draco.aborted) draco = await loadDracoDecoderNode({ maxHeapBytes: 64 << 20 });
    js.push(jsVerdict(bytes));
  }
  const disagree = js.map((v, i) => [i, v, cpp[i]]).filter(([, a, b]) => a !== b && !excused(a, b));
  assert.deepEqual(disagree.slice(0, 5), [], `${disagree.length} of ${images.length} verdicts differ ([index, JS, C++])`);
  return js;
}

const random = seededRandom(12345);

test("the intact file is valid to both", async () => {
  assert.deepEqual(await compare("intact", [small.bytes]), ["valid"]);
});

test("every prefix is rejected by both, at the same place", async () => {
  const prefixes = Array.from({ length: small.bytes.length }, (_, n) => small.bytes.slice(0, n));
  const verdicts = await compare("prefix", prefixes);
  assert.ok(verdicts.every((v) => v !== "valid"));
});

test("3000 single-bit flips are rejected by both, at the same place", async () => {
  const flips = Array.from({ length: 3000 }, () => {
    const b = small.bytes.slice();
    const bit = Math.floor(random() * 8 * b.length);
    b[bit >> 3] ^= 1 << (bit & 7);
    return b;
  });
  assert.ok((await compare("flip", flips)).every((v) => v !== "valid"));
});

test("random edits behind repaired CRCs get the same verdict from both", async () => {
  const edits = Array.from({ length: 1000 }, () => {
    const b = small.bytes.slice();
    for (let k = 0; k < 4; ++k) b[Math.floor(random() * b.length)] = Math.floor(random() * 256);
    return repairCrcs(b);
  });
  const verdicts = await compare("repaired", edits);
  assert.ok(verdicts.filter((v) => v !== "valid").length > 200, "most edits should be caught");
});

test("the targeted edits get the same verdict from both", async () => {
  const b0 = small.bytes;
  const edited = (edit) => {
    const b = b0.slice();
    edit(b);
    return repairCrcs(b);
  };
  const chunks = load32(b0, 32);
  const last = chunks - 1; // STAT, written last
  const retyped = (type, flags) =>
    edited((b) => {
      for (const at of [entry(last), load64(b, entry(last) + 16)]) {
        store32(b, at, type);
        b[at + 6] = flags;
      }
    });
  const type = (s) => [...s].reduce((v, c, i) => v + c.charCodeAt(0) * 256 ** i, 0);
  const geomPayload = (i) => {
    const at = load64(b0, entry(3 + i) + 16);
    return b0.slice(at + 32, at + 32 + load64(b0, entry(3 + i) + 24));
  };
  // Cluster 0's lowest x a quarter below any of its positions: only the seam check sees it.
  const shiftedBounds = edited((b) => {
    const at = load64(b, entry(2) + 16) + 32 + 4 + 12;
    new DataView(b.buffer, b.byteOffset).setFloat32(at, new DataView(b.buffer, b.byteOffset).getFloat32(at, true) - 0.25, true);
  });
  const cases = {
    "wrong magic": (() => {
      const b = b0.slice();
      b[0] = 0x58;
      return b;
    })(),
    "text-mode line endings": Uint8Array.from([...b0.subarray(0, 4), ...b0.subarray(5)]),
    "newer major version": edited((b) => (b[8] = 2)),
    "newer minor version": edited((b) => (b[10] = 9)),
    "unknown critical chunk": retyped(type("ZZZZ"), 1),
    "unknown ancillary chunk": retyped(type("zzzz"), 0),
    "bounce chunk of the wrong size": retyped(type("BNCE"), 0),
    "chunk size beyond the file": edited((b) => store64(b, entry(3) + 24, 2 ** 40)),
    "overlapping chunks": edited((b) => store64(b, entry(4) + 16, load64(b, entry(4) + 16) - 16)),
    "absurd chunk count": edited((b) => store32(b, 32, 0xffffffff)),
    "absurd cluster count": edited((b) => store32(b, load64(b, entry(0) + 16) + 32 + 52, 0x7fffffff)),
    "bad Draco payload": edited((b) => {
      const at = load64(b, entry(3) + 16) + 32;
      for (let k = 0; k < 40; ++k) b[at + 8 + k] ^= 0x5a;
    }),
    "cluster table disagrees with Draco": edited((b) => {
      const at = load64(b, entry(2) + 16) + 32;
      store32(b, at + 4, load32(b, at + 4) + 1);
      store32(b, at + 40, load32(b, at + 40) - 1);
    }),
    "Draco faces near 2^29": replacePayload(b0, 3, rewriteDracoCount(geomPayload(0), 1, 2 ** 29)),
    "Draco vertices near 2^29": replacePayload(b0, 3, rewriteDracoCount(geomPayload(0), 0, 2 ** 29)),
    "Draco symbols beyond the faces": replacePayload(b0, 4, rewriteDracoCount(geomPayload(1), 3, 2 ** 20)),
    "Draco metadata flag": replacePayload(b0, 3, (() => {
      const p = geomPayload(0);
      p[10] |= 0x80;
      return p;
    })()),
    "Draco bitstream 2.1": replacePayload(b0, 3, (() => {
      const p = geomPayload(0);
      p[6] = 1;
      return p;
    })()),
    "Draco payload cut short": replacePayload(b0, 3, geomPayload(0).slice(0, 30)),
    "cluster bounds below the decoded positions": shiftedBounds,
    "a second light chunk": retyped(type("LGHT"), 0),
    "a bounce count of 2^32 - 1": replacePayload(retyped(type("BNCE"), 0), last, Uint8Array.of(255, 255, 255, 255)),
    "a non-zero index on a light chunk": edited((b) => store32(b, entry(last - 1) + 8, 7)),
    "statistics nested 100 deep": replacePayload(b0, last, new TextEncoder().encode("[".repeat(100) + "]".repeat(100))),
    "provenance nested 100 deep": replacePayload(b0, 0, (() => {
      const fixed = b0.slice(load64(b0, entry(0) + 16) + 32, load64(b0, entry(0) + 16) + 32 + 96);
      const text = new TextEncoder().encode("{\"a\":".repeat(100) + "0" + "}".repeat(100));
      const p = new Uint8Array(100 + text.length);
      p.set(fixed);
      store32(p, 96, text.length);
      p.set(text, 100);
      return p;
    })()),
    "a geometry payload 1 MiB longer than its cluster needs": replacePayload(b0, 3, (() => {
      const p = new Uint8Array(geomPayload(0).length + (1 << 20));
      p.set(geomPayload(0));
      return p;
    })()),
  };
  const names = Object.keys(cases);
  const verdicts = await compare("targeted", Object.values(cases));
  const expectValid = new Set(["newer minor version", "unknown ancillary chunk"]);
  names.forEach((n, i) => assert.equal(verdicts[i] === "valid", expectValid.has(n), `${n}: ${verdicts[i]}`));
  // The rules of FORMAT.md's round-two list are caught where they are broken, not by a later check.
  const place = {
    "cluster bounds below the decoded positions": "cluster 0",
    "a second light chunk": "chunk 'PDIR'",
    "a bounce count of 2^32 - 1": "chunk 'BNCE'",
    "a non-zero index on a light chunk": "chunk 'PDIR'",
    "statistics nested 100 deep": "chunk 'STAT'",
    "provenance nested 100 deep": "chunk 'META'",
    "a geometry payload 1 MiB longer than its cluster needs": "chunk 'GEOM' #0",
  };
  for (const [n, start] of Object.entries(place)) assert.ok(verdicts[names.indexOf(n)].startsWith(start), `${n}: ${verdicts[names.indexOf(n)]}`);
  // The viewer's stream reader stops at the cluster, after drawing none past it.
  const shown = [];
  const stream = new ReadableStream({
    start(controller) {
      controller.enqueue(shiftedBounds);
      controller.close();
    },
  });
  await assert.rejects(streamPrts(stream, draco, { onCluster: (c) => shown.push(c.index) }), /cluster 0: decoded bounds differ/);
  assert.deepEqual(shown, []);
});

// The corpus of one file: it, its prefixes every `step` bytes, `flips` single-bit flips, and `edits`
// repaired edits of three bytes each, half of them inside the payload at [table, table + tableSize)
// (every other one of those within its first `head` bytes, where the counts are).
function corpus(b0, table, tableSize, { step, flips, edits, head = tableSize }) {
  const cases = [b0];
  for (let n = 0; n < b0.length; n += step) cases.push(b0.slice(0, n));
  for (let k = 0; k < flips; ++k) {
    const b = b0.slice();
    const bit = Math.floor(random() * 8 * b.length);
    b[bit >> 3] ^= 1 << (bit & 7);
    cases.push(b);
  }
  for (let k = 0; k < edits; ++k) {
    const b = b0.slice();
    const inTable = k % 2 === 0;
    const at = () => table + Math.floor(random() * (k % 4 === 0 ? Math.min(head, tableSize) : tableSize));
    for (let e = 0; e < 3; ++e) b[inTable ? at() : Math.floor(random() * b.length)] = Math.floor(random() * 256);
    cases.push(repairCrcs(b));
  }
  return cases;
}

// A textured bake (MATL, texture coordinates and materials in every GEOM): the same corpus, with
// the edits aimed at the material table as well as anywhere.
test("a textured file's prefixes, flips and repaired edits get the same verdict from both", async () => {
  const textured = bake(dir, "textured", [path.join(DATA, "textured-boxes.glb"), "--keep-textures", "--rays", "16", "--budget", "120", "--cluster-vertices", "64"]);
  const b0 = textured.bytes;
  assert.equal(load32(b0, entry(3)), 0x4c54414d, "MATL is directory entry 3");
  const cases = corpus(b0, load64(b0, entry(3) + 16) + 32, load64(b0, entry(3) + 24), { step: 5, flips: 1500, edits: 1500 });
  const verdicts = await compare("textured", cases);
  assert.equal(verdicts[0], "valid");
  assert.ok(verdicts.filter((v) => v.startsWith("chunk 'MATL'")).length > 100, "edits inside the table are caught there");
});

// A glossy bake (GLOS and the glossy attributes in every GEOM): the same corpus, with half the
// repaired edits inside the glossy table, and targeted lies about its counts.
test("a glossy file's prefixes, flips and repaired edits get the same verdict from both", async () => {
  const glossy = bake(dir, "glossy", ["builtin:box-on-plane", "--rays", "16", "--budget", "400", "--cluster-vertices", "64", "--brdf", "ggx:0.5"]);
  const b0 = glossy.bytes;
  assert.equal(load32(b0, entry(3)), 0x534f4c47, "GLOS is directory entry 3");
  const glos = load64(b0, entry(3) + 16) + 32;
  // Mostly its 16-byte head and the weights' ranges, where the counts and ranges are.
  const cases = corpus(b0, glos, load64(b0, entry(3) + 24), { step: 7, flips: 1000, edits: 1000, head: 80 });
  const head = (edit) => {
    const b = b0.slice();
    edit(b);
    return repairCrcs(b);
  };
  cases.push(head((b) => store32(b, glos + 8, 0)));
  cases.push(head((b) => store32(b, glos + 8, load32(b, glos + 8) + 1)));
  cases.push(head((b) => store32(b, glos + 12, 17)));
  cases.push(head((b) => store32(b, glos, 3)));
  const verdicts = await compare("glossy", cases);
  assert.equal(verdicts[0], "valid");
  assert.ok(verdicts.filter((v) => v.startsWith("chunk 'GLOS'")).length > 100, "edits inside the table are caught there");
  for (const v of verdicts.slice(-4)) assert.ok(v.startsWith("chunk 'GLOS'"), v);
});

// A bounced glossy bake (GLOS version 2, per-channel matrices): a smaller corpus inside its table,
// and the chunk's version made to lie: 1 (the layout's length no longer fits), 3 (unknown, and
// critical) and 0.
test("a bounced glossy file's damage and version lies get the same verdict from both", async () => {
  const bounced = bake(dir, "glossy-bounced", ["builtin:room", "--rays", "16", "--budget", "400", "--cluster-vertices", "64", "--brdf", "phong:8", "--bounces", "1", "--cpca-error", "0.1"]);
  const b0 = bounced.bytes;
  assert.equal(load32(b0, entry(3)), 0x534f4c47, "GLOS is directory entry 3");
  const glos = load64(b0, entry(3) + 16);
  const cases = corpus(b0, glos + 32, load64(b0, entry(3) + 24), { step: 29, flips: 300, edits: 300, head: 80 });
  for (const version of [1, 3, 0]) {
    const b = b0.slice();
    for (const at of [entry(3) + 4, glos + 4]) new DataView(b.buffer, b.byteOffset).setUint16(at, version, true);
    cases.push(repairCrcs(b));
  }
  const verdicts = await compare("glossy-bounced", cases);
  assert.equal(verdicts[0], "valid");
  assert.ok(verdicts.filter((v) => v.startsWith("chunk 'GLOS'")).length > 30, "edits inside the table are caught there");
  // Each refused at the same place by both (the messages are glossy_file_test's): version 1 by the
  // table's length, 3 by the directory that names it, 0 by the table.
  assert.deepEqual(verdicts.slice(-3).map((v) => v.split(" at ")[0]), ["chunk 'GLOS'", "chunk 'PDIR'", "chunk 'GLOS'"]);
});

// A texel bake (LMAP, lightmap coordinates in every GEOM, TILE chunks after the clusters): the same
// corpus, with half the repaired edits inside the lightmap table, and as many more inside a tile's
// zstd frame.
test("a texel file's prefixes, flips and repaired edits get the same verdict from both", async () => {
  const texels = bake(dir, "texels", ["builtin:box-on-plane", "--rays", "16", "--lmax", "1", "--texels", "80", "--cluster-vertices", "64"]);
  const b0 = texels.bytes;
  assert.equal(load32(b0, entry(3)), 0x50414d4c, "LMAP is directory entry 3");
  const lmap = load64(b0, entry(3) + 16) + 32;
  const cases = corpus(b0, lmap, load64(b0, entry(3) + 24), { step: 23, flips: 500, edits: 500, head: 32 });
  const chunks = load32(b0, 32);
  let tile = 0;
  for (let i = 0; i < chunks; ++i) if (load32(b0, entry(i)) === 0x454c4954) tile = i;
  cases.push(...corpus(b0, load64(b0, entry(tile) + 16) + 32, load64(b0, entry(tile) + 24), { step: 1e9, flips: 0, edits: 500 }).slice(2));
  // A tile's zstd frame damaged inside its entropy-coded blocks, behind a repaired CRC, is judged by
  // two decoders: libzstd (C++) and fzstd (JS). Each refuses some such frames the other decodes to
  // other codes (libzstd checks more of the entropy tables, fzstd is stricter on a few header
  // fields); both stay bounded by the tile's size, and a code past the table's bits is refused by
  // both. So where one reader refuses a tile, the other may go on: accept the file, or refuse what it
  // reads after that tile (a later tile, then the clusters and their seams).
  const stage = (v) => {
    const tile = v.match(/^chunk 'TILE' #(\d+)/);
    if (tile) return Number(tile[1]);
    return v === "valid" || v.startsWith("chunk 'GEOM'") || v.startsWith("cluster ") ? Infinity : -1;
  };
  const excused = (js, cpp) => {
    const [a, b] = [stage(js), stage(cpp)];
    return a !== b && Math.min(a, b) >= 0 && (js.startsWith("chunk 'TILE'") || cpp.startsWith("chunk 'TILE'"));
  };
  const verdicts = await compare("texels", cases, excused);
  assert.equal(verdicts[0], "valid");
  assert.ok(verdicts.filter((v) => v.startsWith("chunk 'LMAP'")).length > 50, "edits inside the table are caught there");
  assert.ok(verdicts.filter((v) => v.startsWith("chunk 'TILE'")).length > 50, "edits inside a tile are caught there");
});
