// A reader of .prts files written from format/FORMAT.md alone: the header, the directory, the
// META, QUAN, CTAB, MATL, GLOS, BNCE, LGHT and STAT chunks, and GEOM clusters decoded with Google's draco3d
// (WebAssembly). Every size, offset and count is checked against the bytes before anything is
// allocated for it, every CRC before anything is decoded, and errors name the chunk and its byte
// offset with the same words as the C++ reader, so that the two can be compared verdict by verdict.
//
// Two ways in:
//  - PrtsStreamReader takes bytes in slices of any size (a fetch() body) and hands over each
//    cluster's payload as soon as its chunk is complete and checked; it holds only the incomplete
//    chunk. streamPrts() wraps it around a ReadableStream and decodes as the clusters arrive.
//  - readPrtsFile() takes a whole file and checks it in the order `prts verify` does.
import { parseLightmap, decodeTile } from "./lightmap.js";
import { crc32c } from "./crc32c.js";
import { checkDracoHead } from "./draco_head.js";

export const HEADER_SIZE = 48;
export const CHUNK_HEADER_SIZE = 32;
export const DIRECTORY_ENTRY_SIZE = 32;
export const MAX_LMAX = 7;
export const MAX_CLUSTER_VERTICES = 65535;
const MAGIC = [0x89, 0x50, 0x52, 0x54, 0x0d, 0x0a, 0x1a, 0x0a];
const MAJOR = 1;
const CRITICAL = 1;
const CLUSTER_ROW_SIZE = 36;
const MAX_LIGHT_SOURCE_BYTES = 4096;

const chunkType = (name) =>
  name.charCodeAt(0) | (name.charCodeAt(1) << 8) | (name.charCodeAt(2) << 16) | ((name.charCodeAt(3) << 24) >>> 0);
export const CHUNK = {
  PDIR: chunkType("PDIR") >>> 0,
  META: chunkType("META") >>> 0,
  QUAN: chunkType("QUAN") >>> 0,
  CTAB: chunkType("CTAB") >>> 0,
  GEOM: chunkType("GEOM") >>> 0,
  STAT: chunkType("STAT") >>> 0,
  BNCE: chunkType("BNCE") >>> 0,
  LGHT: chunkType("LGHT") >>> 0,
  MATL: chunkType("MATL") >>> 0,
  GLOS: chunkType("GLOS") >>> 0,
  LMAP: chunkType("LMAP") >>> 0,
  TILE: chunkType("TILE") >>> 0,
};
// The highest version of each chunk type this reader understands.
const KNOWN_VERSION = new Map([...[CHUNK.META, CHUNK.QUAN, CHUNK.CTAB, CHUNK.GEOM, CHUNK.STAT, CHUNK.BNCE, CHUNK.LGHT, CHUNK.MATL, CHUNK.LMAP, CHUNK.TILE].map((t) => [t, 1]), [CHUNK.GLOS, 2]]);

export const ESTIMATORS = ["none", "relative", "absolute", "curvature", "sampled", "uniform"];
export const TRANSFER_MODES = ["unshadowed", "shadowed"];
export const LIGHT_CENTRES = ["none", "+x", "-z"];
export const BRDFS = ["lambert", "phong", "ggx"];
const MAX_CPCA_CLUSTERS = 65535;
const MAX_CPCA_BASIS = 16;
/** Floats in a packed symmetric matrix of lmax (FORMAT.md, GLOS): the upper triangle, row by row. */
export const packedMatrixSize = (lmax) => ((lmax + 1) ** 2 * ((lmax + 1) ** 2 + 1)) / 2;
/** Floats in one of a file's matrices: packed symmetric (GLOS version 1), or a full n x n matrix per
 * channel, row-major, one channel after the other (version 2, a bake with bounces). */
export const matrixFloats = (glossy, meta) => (glossy.perChannel ? meta.channels * (meta.lmax + 1) ** 4 : packedMatrixSize(meta.lmax));
/** Entry (i, j) of channel `channel`'s matrix in a file's matrix layout (matrixFloats). */
export function matrixIndex(glossy, meta, channel, i, j) {
  const k = (meta.lmax + 1) ** 2;
  if (glossy.perChannel) return ((channel % meta.channels) * k + i) * k + j;
  return i <= j ? i * k - (i * (i + 1)) / 2 + j : j * k - (j * (j + 1)) / 2 + i;
}

/** A file the reader refuses. `where` is the part of the message before the first ": " (the
 * chunk and its offset, or "header"); `unsupported` marks a valid file of a version or kind this
 * reader does not know. */
export class PrtsError extends Error {
  constructor(message, { unsupported = false } = {}) {
    super(message);
    this.name = "PrtsError";
    this.unsupported = unsupported;
  }
  get where() {
    const i = this.message.indexOf(": ");
    return i < 0 ? this.message : this.message.slice(0, i);
  }
}
const bad = (message) => new PrtsError(message);

export function chunkTypeName(type) {
  let s = "";
  for (let i = 0; i < 4; ++i) {
    const c = (type >>> (8 * i)) & 0xff;
    s += c >= 0x20 && c < 0x7f ? String.fromCharCode(c) : "?";
  }
  return s;
}

export const alignUp = (n) => Math.ceil(n / 16) * 16;
/** Bytes a chunk occupies: its header, the payload and zero padding to a multiple of 16. */
export const chunkSpan = (payloadSize) => CHUNK_HEADER_SIZE + alignUp(payloadSize);
export const coeffCount = (lmax) => (lmax + 1) * (lmax + 1);

/** "chunk 'TYPE' #i at byte N: ", the prefix of every message about a chunk. */
export function where(entry) {
  let s = `chunk '${chunkTypeName(entry.type)}'`;
  if (entry.type === CHUNK.GEOM || entry.type === CHUNK.TILE) s += ` #${entry.index}`;
  return `${s} at byte ${entry.offset}: `;
}

// Little-endian fields; a read past the end sets `overrun` and yields zero, so a parser checks
// once after its fields.
class ByteReader {
  constructor(bytes) {
    this.bytes = bytes;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.pos = 0;
    this.overrun = false;
  }
  take(n) {
    if (this.pos + n > this.bytes.length) {
      this.overrun = true;
      this.pos = this.bytes.length;
      return -1;
    }
    const at = this.pos;
    this.pos += n;
    return at;
  }
  u16() {
    const at = this.take(2);
    return at < 0 ? 0 : this.view.getUint16(at, true);
  }
  u32() {
    const at = this.take(4);
    return at < 0 ? 0 : this.view.getUint32(at, true);
  }
  i32() {
    const at = this.take(4);
    return at < 0 ? 0 : this.view.getInt32(at, true);
  }
  // u64 as a Number; values past 2^53 become Infinity, which every size check then refuses.
  u64() {
    const at = this.take(8);
    if (at < 0) return 0;
    const v = this.view.getBigUint64(at, true);
    return v > BigInt(Number.MAX_SAFE_INTEGER) ? Infinity : Number(v);
  }
  f32() {
    const at = this.take(4);
    return at < 0 ? 0 : this.view.getFloat32(at, true);
  }
  bytesOf(n) {
    const at = this.take(n);
    return at < 0 ? new Uint8Array(0) : this.bytes.subarray(at, at + n);
  }
  get remaining() {
    return this.bytes.length - this.pos;
  }
}

const utf8 = new TextDecoder("utf-8", { fatal: false });

// ---- the fixed parts ------------------------------------------------------------------------

export function parseHeader(bytes) {
  if (bytes.length < HEADER_SIZE)
    throw bad(`header: file is ${bytes.length} bytes, shorter than the ${HEADER_SIZE}-byte header`);
  if (!MAGIC.every((b, i) => bytes[i] === b)) {
    if (bytes[0] === MAGIC[0] && bytes[1] === 0x50 && bytes[2] === 0x52 && bytes[3] === 0x54)
      throw bad("header: bad magic at byte 0: the line-ending bytes differ, as after a text-mode transfer");
    throw bad("header: not a .prts file (bad magic at byte 0)");
  }
  const r = new ByteReader(bytes.subarray(0, HEADER_SIZE));
  r.bytesOf(8);
  const h = { major: r.u16(), minor: r.u16() };
  const headerSize = r.u32();
  h.fileSize = r.u64();
  h.directoryOffset = r.u64();
  h.chunkCount = r.u32();
  r.u32(); // flags: none defined in 1.x
  r.u32();
  const crc = r.u32();
  if (h.major !== MAJOR)
    throw new PrtsError(`header: major version ${h.major} (this reader reads version ${MAJOR})`, { unsupported: true });
  if (crc !== crc32c(bytes.subarray(0, HEADER_SIZE - 4))) throw bad("header: CRC mismatch (bytes 0-43 are damaged)");
  if (headerSize !== HEADER_SIZE) throw bad(`header: header size ${headerSize}`);
  if (h.directoryOffset !== HEADER_SIZE) throw bad(`header: directory offset ${h.directoryOffset}, expected 48`);
  if (h.fileSize < HEADER_SIZE + CHUNK_HEADER_SIZE) throw bad(`header: file size ${h.fileSize} is too small`);
  if (h.chunkCount * DIRECTORY_ENTRY_SIZE > h.fileSize)
    throw bad(`header: ${h.chunkCount} chunks cannot fit in ${h.fileSize} bytes`);
  return h;
}

function readEntryHead(r) {
  return { type: r.u32(), version: r.u16(), flags: r.u16(), index: r.u32(), crc: r.u32() };
}

function parseChunkHeader(bytes, offset) {
  const at = `chunk header at byte ${offset}: `;
  if (bytes.length < CHUNK_HEADER_SIZE) throw bad(at + "truncated");
  const r = new ByteReader(bytes.subarray(0, CHUNK_HEADER_SIZE));
  const e = readEntryHead(r);
  e.offset = offset;
  e.size = r.u64();
  r.u32();
  if (r.u32() !== crc32c(bytes.subarray(0, CHUNK_HEADER_SIZE - 4))) throw bad(at + "header CRC mismatch");
  return e;
}

// The directory chunk, given the bytes from offset 48 on (at least its whole span).
function parseDirectoryChunk(header, framed) {
  const dir = parseChunkHeader(framed, HEADER_SIZE);
  if (dir.type !== CHUNK.PDIR || !(dir.flags & CRITICAL) || dir.version !== 1)
    throw bad("chunk at byte 48: expected the directory ('PDIR', version 1, critical)");
  if (dir.size !== header.chunkCount * DIRECTORY_ENTRY_SIZE)
    throw bad("chunk 'PDIR' at byte 48: size disagrees with the header's chunk count");
  if (framed.length < CHUNK_HEADER_SIZE + dir.size) throw bad("chunk 'PDIR' at byte 48: truncated");
  const payload = framed.subarray(CHUNK_HEADER_SIZE, CHUNK_HEADER_SIZE + dir.size);
  if (crc32c(payload) !== dir.crc) throw bad("chunk 'PDIR' at byte 48: payload CRC mismatch");
  return parseDirectory(payload, header, HEADER_SIZE + chunkSpan(dir.size));
}

const ONCE_AT_MOST = [CHUNK.BNCE, CHUNK.LGHT, CHUNK.STAT];

function parseDirectory(payload, header, directoryEnd) {
  const at0 = "chunk 'PDIR' at byte 48: ";
  const r = new ByteReader(payload);
  const entries = [];
  let expected = directoryEnd;
  let nextCluster = 0;
  let nextTile = 0;
  const required = [CHUNK.META, CHUNK.QUAN, CHUNK.CTAB];
  for (let i = 0; i < header.chunkCount; ++i) {
    const e = readEntryHead(r);
    e.offset = r.u64();
    e.size = r.u64();
    entries.push(e);
    const at = `${at0}entry ${i} ('${chunkTypeName(e.type)}'): `;
    // Chunks tile the file in directory order, so a stream reader never seeks and none overlap.
    if (e.offset !== expected)
      throw bad(`${at}offset ${e.offset}, expected ${expected} (chunks must follow each other without gaps or overlap)`);
    if (e.size > header.fileSize || e.offset + chunkSpan(e.size) > header.fileSize)
      throw bad(`${at}size ${e.size} runs past the end of the file (${header.fileSize} bytes)`);
    expected = e.offset + chunkSpan(e.size);
    if (i < 3) {
      if (e.type !== required[i])
        throw bad(`${at}expected '${chunkTypeName(required[i])}' (the file starts META, QUAN, CTAB)`);
    } else if (required.includes(e.type)) {
      throw bad(`${at}a second '${chunkTypeName(e.type)}' chunk`);
    } else if (e.type === CHUNK.MATL && i !== 3) {
      throw bad(`${at}the material table must follow CTAB, once, before every cluster`);
    } else if (e.type === CHUNK.GLOS && i !== 3 + (entries[3].type === CHUNK.MATL ? 1 : 0)) {
      throw bad(`${at}the glossy table must follow CTAB (and MATL), once, before every cluster`);
    } else if (e.type === CHUNK.LMAP && entries.slice(3, i).some((x) => x.type !== CHUNK.MATL && x.type !== CHUNK.GLOS)) {
      throw bad(`${at}the lightmap table must follow CTAB (and MATL and GLOS), once, before every cluster`);
    } else if (e.type === CHUNK.GEOM && nextTile > 0) {
      throw bad(`${at}a geometry chunk after a tile (tiles follow every cluster)`);
    } else if (ONCE_AT_MOST.includes(e.type) && entries.slice(0, i).some((earlier) => earlier.type === e.type)) {
      throw bad(`${at}a second '${chunkTypeName(e.type)}' chunk`);
    }
    if (e.type !== CHUNK.GEOM && e.type !== CHUNK.TILE && e.index !== 0)
      throw bad(`${at}index ${e.index} (only geometry and tile chunks carry one; 0 here)`);
    if (e.type === CHUNK.TILE) {
      if (!(e.flags & CRITICAL)) throw bad(`${at}tile chunks must be critical`);
      if (e.index !== nextTile) throw bad(`${at}tile index ${e.index}, expected ${nextTile}`);
      if (!entries.slice(0, i).some((x) => x.type === CHUNK.LMAP)) throw bad(`${at}a tile without a lightmap table`);
      ++nextTile;
    }
    const known = KNOWN_VERSION.get(e.type) ?? 0;
    if ((known === 0 || e.version > known) && e.flags & CRITICAL)
      throw new PrtsError(at + (known ? `version ${e.version} of a critical chunk` : "unknown critical chunk type"), {
        unsupported: true,
      });
    if (e.type === CHUNK.GEOM) {
      if (!(e.flags & CRITICAL)) throw bad(`${at}geometry chunks must be critical`);
      if (e.index !== nextCluster) throw bad(`${at}cluster index ${e.index}, expected ${nextCluster}`);
      ++nextCluster;
    }
  }
  if (header.chunkCount < 3) throw bad(`${at0}the file needs META, QUAN and CTAB chunks`);
  if (expected !== header.fileSize)
    throw bad(`${at0}chunks end at byte ${expected} but the file size is ${header.fileSize}`);
  return entries;
}

// The chunk's bytes (padding included) against its directory entry: header, payload CRC, zero padding.
function checkFramedChunk(entry, framed) {
  const h = parseChunkHeader(framed, entry.offset);
  if (
    h.type !== entry.type ||
    h.version !== entry.version ||
    h.flags !== entry.flags ||
    h.index !== entry.index ||
    h.crc !== entry.crc ||
    h.size !== entry.size
  )
    throw bad(where(entry) + "chunk header disagrees with the directory");
  const span = chunkSpan(entry.size);
  if (framed.length < span) throw bad(where(entry) + "truncated");
  if (crc32c(framed.subarray(CHUNK_HEADER_SIZE, CHUNK_HEADER_SIZE + entry.size)) !== entry.crc)
    throw bad(where(entry) + "payload CRC mismatch (the chunk is damaged)");
  // Padding lies outside every CRC; requiring zeros keeps every bit of the file checked.
  for (let i = CHUNK_HEADER_SIZE + entry.size; i < span; ++i)
    if (framed[i] !== 0) throw bad(`${where(entry)}non-zero padding at byte ${entry.offset + i}`);
  return framed.subarray(CHUNK_HEADER_SIZE, CHUNK_HEADER_SIZE + entry.size);
}

function parseMetadata(payload, offset) {
  const at = `chunk 'META' at byte ${offset}: `;
  const r = new ByteReader(payload);
  const m = {
    metresPerUnit: r.f32(),
    shConvention: r.u32(),
    lmax: r.u32(),
    channels: r.u32(),
    transferMode: r.u32(),
    rays: r.u32(),
    seed: r.u64(),
    rayOffset: r.f32(),
    estimator: r.u32(),
    budget: r.u64(),
    tolerance: r.f32(),
    clusterCount: r.u32(),
    vertexCount: r.u64(),
    triangleCount: r.u64(),
    boundsLo: [r.f32(), r.f32(), r.f32()],
    boundsHi: [r.f32(), r.f32(), r.f32()],
  };
  const textSize = r.u32();
  if (r.overrun || r.remaining !== textSize)
    throw bad(`${at}payload of ${payload.length} bytes does not match its fields`);
  m.provenance = utf8.decode(r.bytesOf(textSize));
  if (jsonNestingDepth(m.provenance) > MAX_JSON_NESTING)
    throw bad(`${at}the provenance nests deeper than ${MAX_JSON_NESTING} levels`);
  if (m.shConvention !== 1) throw new PrtsError(`${at}SH convention ${m.shConvention}`, { unsupported: true });
  if (m.lmax > MAX_LMAX) throw bad(`${at}lmax ${m.lmax} exceeds ${MAX_LMAX}`);
  if (m.channels !== 1 && m.channels !== 3) throw bad(`${at}channels ${m.channels}`);
  if (m.transferMode > 1) throw bad(`${at}transfer mode ${m.transferMode}`);
  if (m.estimator > 5) throw bad(`${at}estimator ${m.estimator}`);
  if (![m.metresPerUnit, m.rayOffset, m.tolerance].every(Number.isFinite)) throw bad(`${at}non-finite number`);
  for (let i = 0; i < 3; ++i)
    if (!Number.isFinite(m.boundsLo[i]) || !Number.isFinite(m.boundsHi[i]) || m.boundsLo[i] > m.boundsHi[i])
      throw bad(`${at}invalid bounds`);
  if (m.triangleCount > 0 && m.clusterCount === 0) throw bad(`${at}triangles but no clusters`);
  m.coeffs = coeffCount(m.lmax);
  m.stride = m.channels * m.coeffs;
  return m;
}

function parseQuantization(payload, offset, meta) {
  const at = `chunk 'QUAN' at byte ${offset}: `;
  const r = new ByteReader(payload);
  const q = {
    positionBits: r.u32(),
    positionOrigin: [r.f32(), r.f32(), r.f32()],
    positionRange: r.f32(),
    normalBits: r.u32(),
    shBits: r.u32(),
  };
  const count = r.u32();
  if (r.overrun || count !== meta.stride || r.remaining !== count * 8)
    throw bad(`${at}expected ${meta.stride} SH ranges (channels x coefficients)`);
  q.shMin = new Float32Array(count);
  q.shStep = new Float32Array(count);
  for (let i = 0; i < count; ++i) {
    q.shMin[i] = r.f32();
    q.shStep[i] = r.f32();
    if (!Number.isFinite(q.shMin[i]) || !Number.isFinite(q.shStep[i]) || q.shStep[i] < 0)
      throw bad(`${at}SH range ${i} is not finite and non-negative`);
  }
  if (q.positionBits < 1 || q.positionBits > 30) throw bad(`${at}position bits ${q.positionBits}`);
  if (q.normalBits < 1 || q.normalBits > 30) throw bad(`${at}normal bits ${q.normalBits}`);
  if (q.shBits < 1 || q.shBits > 16) throw bad(`${at}SH bits ${q.shBits}`);
  if (!(q.positionRange > 0) || !Number.isFinite(q.positionRange)) throw bad(`${at}position range must be positive`);
  if (!q.positionOrigin.every(Number.isFinite)) throw bad(`${at}non-finite position origin`);
  q.positionStep = q.positionRange / (2 ** q.positionBits - 1);
  return q;
}

function parseClusterTable(payload, offset, meta) {
  const at0 = `chunk 'CTAB' at byte ${offset}: `;
  const r = new ByteReader(payload);
  const count = r.u32();
  if (r.overrun || count !== meta.clusterCount || r.remaining !== count * CLUSTER_ROW_SIZE)
    throw bad(`${at0}does not hold the ${meta.clusterCount} clusters META declares`);
  const clusters = [];
  let vertices = 0;
  let triangles = 0;
  for (let i = 0; i < count; ++i) {
    const c = {
      vertexCount: r.u32(),
      triangleCount: r.u32(),
      shBytes: r.u32(),
      boundsLo: [r.f32(), r.f32(), r.f32()],
      boundsHi: [r.f32(), r.f32(), r.f32()],
    };
    const at = `${at0}cluster ${i}: `;
    if (c.vertexCount < 3 || c.vertexCount > MAX_CLUSTER_VERTICES)
      throw bad(`${at}${c.vertexCount} vertices (allowed: 3 to 65535)`);
    if (c.triangleCount === 0 || c.triangleCount > 4 * c.vertexCount)
      throw bad(`${at}${c.triangleCount} triangles for ${c.vertexCount} vertices`);
    for (let k = 0; k < 3; ++k)
      if (!Number.isFinite(c.boundsLo[k]) || !Number.isFinite(c.boundsHi[k]) || c.boundsLo[k] > c.boundsHi[k])
        throw bad(`${at}invalid bounds`);
    vertices += c.vertexCount;
    triangles += c.triangleCount;
    clusters.push(c);
  }
  if (vertices !== meta.vertexCount || triangles !== meta.triangleCount)
    throw bad(
      `${at0}cluster counts sum to ${vertices} vertices and ${triangles} triangles; META says ${meta.vertexCount} and ${meta.triangleCount}`,
    );
  return clusters;
}

function parseLight(payload, offset) {
  const at = `chunk 'LGHT' at byte ${offset}: `;
  const r = new ByteReader(payload);
  const light = { lmax: r.u32() };
  const centre = r.u32();
  const nameBytes = r.u32();
  if (r.overrun) throw bad(`${at}shorter than its 12-byte head`);
  if (light.lmax > 7) throw bad(`${at}lmax ${light.lmax} (at most 7)`);
  if (centre > 2) throw bad(`${at}image centre ${centre} (0 to 2)`);
  light.centre = LIGHT_CENTRES[centre];
  if (nameBytes > MAX_LIGHT_SOURCE_BYTES) throw bad(`${at}a source name of ${nameBytes} bytes (at most 4096)`);
  const count = 3 * coeffCount(light.lmax);
  if (r.remaining !== nameBytes + 4 * count)
    throw bad(`${at}expected ${nameBytes} name bytes and ${count} coefficients, found ${r.remaining} bytes`);
  light.source = utf8.decode(r.bytesOf(nameBytes));
  light.coeffs = new Float32Array(count);
  for (let i = 0; i < count; ++i)
    if (!Number.isFinite((light.coeffs[i] = r.f32()))) throw bad(`${at}a coefficient is not finite`);
  return light;
}

const MAX_BOUNCE_COUNT = 16;
const MAX_JSON_NESTING = 64;

/** How deep the brackets of a JSON text nest, strings skipped; no parse, so a hostile text costs one pass. */
export function jsonNestingDepth(text) {
  let depth = 0;
  let deepest = 0;
  let inString = false;
  let escaped = false;
  for (let i = 0; i < text.length; ++i) {
    const c = text.charCodeAt(i);
    if (inString) {
      if (escaped) escaped = false;
      else if (c === 0x5c) escaped = true;
      else if (c === 0x22) inString = false;
    } else if (c === 0x22) inString = true;
    else if (c === 0x5b || c === 0x7b) deepest = Math.max(deepest, ++depth);
    else if ((c === 0x5d || c === 0x7d) && depth > 0) --depth;
  }
  return deepest;
}

/** The longest GEOM payload a cluster's attributes and indices could need (FORMAT.md, CTAB). */
function maxGeometryPayload(row, meta, textured, glossy, lightmap) {
  const perVertex =
    12 + 12 + 6 + 2 * meta.stride + (textured ? 10 : 0) + (glossy ? 2 + 2 * MAX_CPCA_BASIS + 8 : 0) + (lightmap ? 4 : 0);
  return 4096 + 2 * (row.vertexCount * perVertex + row.triangleCount * 12);
}

// One of the prefix chunks or an ancillary chunk, into `info`.
function readFixedChunk(entry, payload, info) {
  if (entry.type === CHUNK.META) info.meta = parseMetadata(payload, entry.offset);
  else if (entry.type === CHUNK.QUAN) info.quant = parseQuantization(payload, entry.offset, info.meta);
  else if (entry.type === CHUNK.CTAB) {
    info.clusters = parseClusterTable(payload, entry.offset, info.meta);
    info.clusterChunk = [];
    info.chunks.forEach((e, i) => e.type === CHUNK.GEOM && info.clusterChunk.push(i));
    if (info.clusterChunk.length !== info.meta.clusterCount)
      throw bad(
        `${where(entry)}the directory lists ${info.clusterChunk.length} geometry chunks for ${info.meta.clusterCount} clusters`,
      );
    // Draco sizes some tables from a payload's length, so none may be longer than its cluster could need.
    const inPrefix = (type) => info.chunks.slice(3, 5).some((e) => e.type === type);
    const textured = inPrefix(CHUNK.MATL);
    const glossy = inPrefix(CHUNK.GLOS);
    const lightmap = info.chunks.slice(3, 6).some((e) => e.type === CHUNK.LMAP);
    info.clusters.forEach((row, i) => {
      const geom = info.chunks[info.clusterChunk[i]];
      const most = maxGeometryPayload(row, info.meta, textured, glossy, lightmap);
      if (geom.size > most)
        throw bad(
          `${where(geom)}payload of ${geom.size} bytes, more than its cluster's ${row.vertexCount} vertices and ${row.triangleCount} triangles can need (${most})`,
        );
    });
  } else if (entry.type === CHUNK.BNCE && entry.version === 1) {
    if (payload.length !== 4) throw bad(where(entry) + "must hold one u32, the bounce count");
    info.bounces = new DataView(payload.buffer, payload.byteOffset, 4).getUint32(0, true);
    if (info.bounces > MAX_BOUNCE_COUNT) throw bad(`${where(entry)}${info.bounces} bounces (at most ${MAX_BOUNCE_COUNT})`);
  } else if (entry.type === CHUNK.LGHT && entry.version === 1) info.light = parseLight(payload, entry.offset);
  else if (entry.type === CHUNK.STAT && entry.version === 1) {
    info.stats = utf8.decode(payload);
    if (jsonNestingDepth(info.stats) > MAX_JSON_NESTING)
      throw bad(`${where(entry)}JSON nested deeper than ${MAX_JSON_NESTING} levels`);
  }
  else if (entry.type === CHUNK.MATL) info.materials = parseMaterials(payload, entry.offset);
  else if (entry.type === CHUNK.GLOS) info.glossy = parseGlossy(payload, entry.offset, entry.version, info.meta);
  else if (entry.type === CHUNK.LMAP) {
    info.lightmap = parseLightmap(new ByteReader(payload), `chunk 'LMAP' at byte ${entry.offset}: `, info.meta.stride, bad);
    info.tileChunk = [];
    info.chunks.forEach((e, i) => e.type === CHUNK.TILE && info.tileChunk.push(i));
    if (info.tileChunk.length !== info.lightmap.tiles.length)
      throw bad(`${where(entry)}the directory lists ${info.tileChunk.length} tile chunks for ${info.lightmap.tiles.length} tiles`);
    // A tile's payload is no longer than its planes stored raw (zstd's bound) and a frame header.
    const planes = info.lightmap.tile ** 2 * info.meta.stride * 2;
    for (const k of info.tileChunk) {
      const tile = info.chunks[k];
      if (tile.size > planes + Math.floor(planes / 128) + 1024)
        throw bad(`${where(tile)}payload of ${tile.size} bytes, more than a tile's codes can take compressed`);
    }
  }
}

/** Decodes TILE chunk `entry`'s checked payload into info.tiles (in index order). */
function readTile(entry, payload, info) {
  info.tiles.push(decodeTile(payload, info.lightmap, info.meta.stride, entry.index, where(entry), bad));
}

/** GLOS (FORMAT.md): the BRDF, the weights' ranges, the clusters' mean and basis matrices. */
function parseGlossy(payload, offset, version, meta) {
  const where = `chunk 'GLOS' at byte ${offset}: `;
  if (version !== 1 && version !== 2) throw bad(`${where}version ${version} (1 or 2)`);
  const r = new ByteReader(payload);
  const brdf = r.u32();
  const t = { brdf: BRDFS[brdf] ?? "unknown", parameterScale: r.f32(), clusters: r.u32(), basis: r.u32(), perChannel: version === 2 };
  if (r.overrun) throw bad(`${where}shorter than its 16-byte head`);
  if (brdf !== 1 && brdf !== 2) throw bad(`${where}BRDF ${brdf} (1 Phong, 2 GGX)`);
  const most = t.brdf === "ggx" ? 1 : 1e6;
  if (!(t.parameterScale >= 0 && t.parameterScale <= most))
    throw bad(`${where}parameter scale outside [0, ${t.brdf === "ggx" ? "1" : "1e6"}]`);
  if (t.clusters < 1 || t.clusters > MAX_CPCA_CLUSTERS || t.basis < 1 || t.basis > MAX_CPCA_BASIS)
    throw bad(`${where}${t.clusters} clusters of ${t.basis} basis matrices (1 to 65535, 1 to 16)`);
  // The exact length follows from the counts: nothing is allocated before it is known to be there.
  const packed = matrixFloats(t, meta);
  const floats = 2 * t.basis + t.clusters * (1 + t.basis) * packed;
  if (r.remaining !== 4 * floats)
    throw bad(`${where}${r.remaining} bytes after the head; ${t.clusters} clusters of ${t.basis} basis matrices of ${packed} floats take ${4 * floats}`);
  t.weightMin = new Float32Array(t.basis);
  t.weightStep = new Float32Array(t.basis);
  for (let k = 0; k < t.basis; ++k) {
    t.weightMin[k] = r.f32();
    t.weightStep[k] = r.f32();
    if (!Number.isFinite(t.weightMin[k]) || !Number.isFinite(t.weightStep[k]) || t.weightStep[k] < 0)
      throw bad(`${where}weight range ${k} is not finite with a step >= 0`);
  }
  t.means = new Float32Array(t.clusters * packed);
  t.bases = new Float32Array(t.clusters * t.basis * packed);
  for (const values of [t.means, t.bases])
    for (let i = 0; i < values.length; ++i) {
      values[i] = r.f32();
      if (!Number.isFinite(values[i])) throw bad(`${where}a matrix entry is not finite`);
    }
  return t;
}

const MAX_MATERIALS = 65535;
const MAX_NAME_BYTES = 4096;
const MAX_IMAGE_BYTES = 256 * 2 ** 20;
const WRAP_MODES = ["repeat", "clamp", "mirror"];
const PNG_SIGNATURE = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];

/** MATL (FORMAT.md): the texture coordinates' grid, the materials and their images. */
function parseMaterials(payload, offset) {
  const where = `chunk 'MATL' at byte ${offset}: `;
  const r = new ByteReader(payload);
  const text = (at) => {
    const n = r.u32();
    if (r.overrun || n > MAX_NAME_BYTES || n > r.remaining)
      throw bad(`${at}a name of ${n} bytes (at most ${MAX_NAME_BYTES}, inside the chunk)`);
    return utf8.decode(r.bytesOf(n));
  };
  const t = { uvBits: r.u32(), uvOrigin: [r.f32(), r.f32()], uvRange: r.f32(), materials: [], images: [] };
  const count = r.u32();
  if (r.overrun) throw bad(`${where}shorter than its 20-byte head`);
  if (t.uvBits < 1 || t.uvBits > 30) throw bad(`${where}texture coordinate bits ${t.uvBits}`);
  if (!Number.isFinite(t.uvOrigin[0]) || !Number.isFinite(t.uvOrigin[1]) || !(t.uvRange > 0) || !Number.isFinite(t.uvRange))
    throw bad(`${where}the texture coordinates' grid is not finite and positive`);
  if (count === 0 || count > MAX_MATERIALS || count > Math.floor(r.remaining / 28))
    throw bad(`${where}${count} materials (1 to 65535, 28 bytes each at least)`);
  for (let i = 0; i < count; ++i) {
    const at = `${where}material ${i}: `;
    const m = { name: text(at) };
    m.baseColour = [r.f32(), r.f32(), r.f32()];
    m.image = r.i32();
    const wrap = [r.u32(), r.u32()];
    if (r.overrun) throw bad(`${at}cut short`);
    if (!m.baseColour.every((c) => c >= 0 && c <= 1)) throw bad(`${at}a base colour outside [0, 1]`);
    if (wrap[0] > 2 || wrap[1] > 2) throw bad(`${at}wrap modes ${wrap[0]}, ${wrap[1]} (0 to 2)`);
    m.wrap = wrap.map((w) => WRAP_MODES[w]);
    t.materials.push(m);
  }
  const images = r.u32();
  if (r.overrun || images > count || images > Math.floor(r.remaining / 16))
    throw bad(`${where}${images} images for ${count} materials`);
  for (let i = 0; i < images; ++i) {
    const at = `${where}image ${i}: `;
    const kind = r.u32();
    if (kind !== 1 && kind !== 2) throw bad(`${at}kind ${kind} (1 PNG, 2 JPEG)`);
    const name = text(at);
    const n = r.u64();
    if (r.overrun || n > MAX_IMAGE_BYTES || n > r.remaining) throw bad(`${at}${n} bytes (at most 256 MiB, inside the chunk)`);
    const bytes = r.bytesOf(n).slice();
    const png = n >= 8 && PNG_SIGNATURE.every((b, k) => bytes[k] === b);
    const jpeg = n >= 3 && bytes[0] === 0xff && bytes[1] === 0xd8 && bytes[2] === 0xff;
    if ((kind === 1 && !png) || (kind === 2 && !jpeg))
      throw bad(`${at}the bytes are not the ${png || jpeg ? "kind it says" : "PNG or JPEG it says"}`);
    t.images.push({ kind: kind === 1 ? "png" : "jpeg", mimeType: kind === 1 ? "image/png" : "image/jpeg", name, bytes });
  }
  if (r.remaining !== 0) throw bad(`${where}${r.remaining} bytes after the last image`);
  for (const [i, m] of t.materials.entries())
    if (m.image < -1 || m.image >= images) throw bad(`${where}material ${i}: image ${m.image} is not in the table (${images})`);
  t.uvStep = t.uvRange / (2 ** t.uvBits - 1);
  return t;
}

function newInfo(header, chunks) {
  return {
    major: header.major,
    minor: header.minor,
    fileSize: header.fileSize,
    chunks,
    clusterChunk: [],
    meta: null,
    quant: null,
    clusters: [],
    bounces: 0,
    light: null,
    stats: "",
    materials: null, // MATL: a textured bake's (prtbake --keep-textures)
    glossy: null, // GLOS: a glossy bake's (prtbake --brdf phong:N | ggx:R)
    lightmap: null, // LMAP: a texel bake's (prtbake --texels N)
    tileChunk: [],
    tiles: [], // decoded TILE chunks, in index order (lightmap.js: assembleLightmap)
  };
}

// ---- clusters -------------------------------------------------------------------------------

/**
 * Decodes cluster `index` from its checked GEOM payload with the draco3d decoder module `draco`.
 * Returns { index, vertexCount, positions, normals, albedo (Float32Array, 3 per vertex), codes
 * (Uint16Array, meta.stride per vertex: the quantized SH, channel-major), triangles (Uint16Array),
 * in a textured file uv (Float32Array, 2 per vertex) and material (Uint16Array), and in a glossy
 * file glossyCluster (Uint16Array), weightCodes (Uint16Array, basis per vertex) and specularCodes
 * (Uint16Array, 4 per vertex: F0 RGB and the BRDF parameter; dequantizeGlossy turns both into values) }.
 * Throws a PrtsError that names the chunk. The Draco stream's head is checked against the
 * cluster table before the decoder sees it, and the decoded mesh against the table after.
 */
export function decodeCluster(draco, info, index, payload) {
  const entry = info.chunks[info.clusterChunk[index]];
  const at = where(entry);
  const row = info.clusters[index];
  const { meta, quant } = info;
  const refusal = checkDracoHead(payload, {
    faces: row.triangleCount,
    points: row.vertexCount,
    attributeConnectivities: 2 + meta.channels + (info.materials ? 2 : 0) + (info.glossy ? 3 : 0) + (info.lightmap ? 1 : 0),
  });
  if (refusal) throw bad(at + refusal);
  if (draco.aborted) throw bad(`${at}Draco: the decoder aborted on an earlier stream; load a fresh one`);
  const decoder = new draco.Decoder();
  const mesh = new draco.Mesh();
  try {
    let status;
    try {
      status = decoder.DecodeArrayToMesh(payload, payload.length, mesh);
    } catch (e) {
      if (draco.aborted)
        throw bad(`${at}Draco: decoding needs more than the decoder's ${draco.maxHeapBytes >> 20} MB heap (or the stream is corrupt)`);
      throw bad(`${at}Draco: the decoder failed (${e.message ?? e})`);
    }
    if (!status.ok()) throw bad(`${at}Draco: ${status.error_msg()}`);
    const n = mesh.num_points();
    const faces = mesh.num_faces();
    if (n !== row.vertexCount || faces !== row.triangleCount)
      throw bad(
        `${at}Draco mesh has ${n} vertices and ${faces} triangles; the cluster table says ${row.vertexCount} and ${row.triangleCount}`,
      );
    const attrs = attributesOf(draco, decoder, mesh, meta, quant, info.materials, info.glossy, info.lightmap);
    if (typeof attrs === "string") throw bad(at + attrs);
    const out = { index, vertexCount: n };
    out.positions = floats(draco, decoder, mesh, attrs.position, 3, n);
    out.normals = floats(draco, decoder, mesh, attrs.normal, 3, n);
    const rgb = uint16s(draco, decoder, mesh, attrs.colour, 3, n);
    out.albedo = new Float32Array(3 * n);
    for (let i = 0; i < 3 * n; ++i) out.albedo[i] = rgb[i] / 65535;
    const o = quant.positionOrigin;
    const slack = quant.positionStep;
    for (let p = 0; p < n; ++p)
      for (let k = 0; k < 3; ++k) {
        const x = out.positions[3 * p + k];
        if (!Number.isFinite(x) || x < o[k] - slack || x > o[k] + quant.positionRange + slack)
          throw bad(`${at}vertex ${p}: position outside the quantization cube`);
        if (!Number.isFinite(out.normals[3 * p + k])) throw bad(`${at}vertex ${p}: bad normal`);
      }
    const k = meta.coeffs;
    const maxCode = 2 ** quant.shBits - 1;
    out.codes = new Uint16Array(n * meta.stride);
    for (let c = 0; c < meta.channels; ++c) {
      const q = uint16s(draco, decoder, mesh, attrs.sh[c], k, n);
      for (let p = 0; p < n; ++p)
        for (let i = 0; i < k; ++i) {
          const v = q[p * k + i];
          if (v > maxCode) throw bad(`${at}vertex ${p}: SH value above the quantization range`);
          out.codes[p * meta.stride + c * k + i] = v;
        }
    }
    if (info.materials) {
      // Texture coordinates lie on the table's grid, materials below its count.
      const t = info.materials;
      out.uv = floats(draco, decoder, mesh, attrs.uv, 2, n);
      out.material = uint16s(draco, decoder, mesh, attrs.material, 1, n);
      for (let p = 0; p < n; ++p) {
        for (let k = 0; k < 2; ++k) {
          const x = out.uv[2 * p + k];
          if (!Number.isFinite(x) || x < t.uvOrigin[k] - t.uvStep || x > t.uvOrigin[k] + t.uvRange + t.uvStep)
            throw bad(`${at}vertex ${p}: texture coordinate outside the material table's grid`);
        }
        if (out.material[p] >= t.materials.length)
          throw bad(`${at}vertex ${p}: material ${out.material[p]} is not in the table (${t.materials.length})`);
      }
    }
    if (info.glossy) {
      const g = info.glossy;
      out.glossyCluster = uint16s(draco, decoder, mesh, attrs.glossy[0], 1, n);
      for (let p = 0; p < n; ++p)
        if (out.glossyCluster[p] >= g.clusters)
          throw bad(`${at}vertex ${p}: CPCA cluster ${out.glossyCluster[p]} is not in the glossy table (${g.clusters})`);
      out.weightCodes = uint16s(draco, decoder, mesh, attrs.glossy[1], g.basis, n);
      out.specularCodes = uint16s(draco, decoder, mesh, attrs.glossy[2], 4, n);
    }
    if (info.lightmap) {
      const codes = uint16s(draco, decoder, mesh, attrs.lightmap, 2, n);
      out.lightmapUv = new Float32Array(2 * n);
      for (let i = 0; i < 2 * n; ++i) out.lightmapUv[i] = codes[i] / 65535;
    }
    out.triangles = triangles(draco, decoder, mesh, faces);
    for (let f = 0; f < 3 * faces; ++f)
      if (out.triangles[f] >= n) throw bad(`${at}triangle ${Math.floor(f / 3)}: vertex index out of range`);
    return out;
  } finally {
    if (!draco.aborted) {
      draco.destroy(mesh);
      draco.destroy(decoder);
    }
  }
}

// The kinds of attribute FORMAT.md lists, with their component counts and types, or why not: with
// a material table also a texture coordinate and, after the SH, the material.
function attributesOf(draco, decoder, mesh, meta, quant, materials, glossy, lightmap) {
  const shType = quant.shBits <= 8 ? draco.DT_UINT8 : draco.DT_UINT16;
  const found = { position: [], normal: [], colour: [], sh: [], uv: [], other: 0 };
  for (let i = 0; i < mesh.num_attributes(); ++i) {
    const a = decoder.GetAttribute(mesh, i);
    const type = a.attribute_type();
    if (type === draco.POSITION) found.position.push(a);
    else if (type === draco.NORMAL) found.normal.push(a);
    else if (type === draco.COLOR) found.colour.push(a);
    else if (type === draco.GENERIC) found.sh.push(a);
    else if (type === draco.TEX_COORD && materials) found.uv.push(a);
    else ++found.other;
  }
  const one = (list, components, dataType) =>
    list.length === 1 &&
    list[0].num_components() === components &&
    (dataType === undefined || list[0].data_type() === dataType);
  const textured = materials ? 1 : 0;
  const extra = (glossy ? 3 : 0) + (lightmap ? 1 : 0);
  const generic = meta.channels + textured + extra;
  if (materials && (!one(found.uv, 2) || found.sh.length !== generic))
    return "Draco mesh of a textured bake lacks a 2-component texture coordinate or its material";
  if (glossy) {
    if (found.sh.length !== generic) return "Draco mesh of a glossy bake lacks its CPCA cluster, weights or specular";
    const components = [1, glossy.basis, 4];
    const names = ["CPCA cluster", "CPCA weights", "specular"];
    for (let i = 0; i < 3; ++i) {
      const a = found.sh[meta.channels + textured + i];
      if (a.num_components() !== components[i] || a.data_type() !== draco.DT_UINT16)
        return `the ${names[i]} attribute is not ${components[i]} 16-bit components`;
    }
  }
  if (lightmap) {
    if (found.sh.length !== generic) return "Draco mesh of a texel bake lacks its lightmap coordinates";
    const a = found.sh[generic - 1];
    if (a.num_components() !== 2 || a.data_type() !== draco.DT_UINT16)
      return "the lightmap coordinate attribute is not 2 16-bit components";
  }
  if (materials && (found.sh[meta.channels].num_components() !== 1 || found.sh[meta.channels].data_type() !== draco.DT_UINT16))
    return "the material attribute is not one 16-bit component";
  if (
    mesh.num_attributes() !== 3 + meta.channels + 2 * textured + extra ||
    found.other ||
    !one(found.position, 3) ||
    !one(found.normal, 3) ||
    !one(found.colour, 3, draco.DT_UINT16)
  )
    return "Draco mesh lacks 3-component positions, normals or 16-bit albedo, or has other attributes";
  if (found.sh.length !== generic) return `expected ${meta.channels} SH attributes`;
  for (let c = 0; c < meta.channels; ++c)
    if (found.sh[c].num_components() !== meta.coeffs || found.sh[c].data_type() !== shType)
      return `SH attribute ${c} has the wrong component count or type`;
  return {
    position: found.position[0],
    normal: found.normal[0],
    colour: found.colour[0],
    sh: found.sh.slice(0, meta.channels),
    uv: found.uv[0],
    material: found.sh[meta.channels],
    glossy: found.sh.slice(meta.channels + textured, meta.channels + textured + (glossy ? 3 : 0)),
    lightmap: found.sh[generic - 1],
  };
}

// Copies an attribute out of the WebAssembly heap, converted by Draco to the given type.
function copyOut(draco, n, bytesPer, View, fill) {
  const bytes = n * bytesPer;
  const ptr = draco._malloc(bytes);
  try {
    if (!fill(ptr, bytes)) throw bad("Draco could not convert an attribute");
    return new View(draco.HEAPU8.buffer, ptr, bytes / View.BYTES_PER_ELEMENT).slice();
  } finally {
    draco._free(ptr);
  }
}
const floats = (draco, decoder, mesh, a, comps, n) =>
  copyOut(draco, n * comps, 4, Float32Array, (ptr, bytes) =>
    decoder.GetAttributeDataArrayForAllPoints(mesh, a, draco.DT_FLOAT32, bytes, ptr),
  );
const uint16s = (draco, decoder, mesh, a, comps, n) =>
  copyOut(draco, n * comps, 2, Uint16Array, (ptr, bytes) =>
    decoder.GetAttributeDataArrayForAllPoints(mesh, a, draco.DT_UINT16, bytes, ptr),
  );
const triangles = (draco, decoder, mesh, faces) =>
  copyOut(draco, faces * 3, 2, Uint16Array, (ptr, bytes) => decoder.GetTrianglesUInt16Array(mesh, bytes, ptr));

/** The SH values of a decoded cluster: min + code * step per coefficient (FORMAT.md, QUAN), in
 * single precision as the C++ reader computes them (each double result rounded to float is the
 * float operation's result), so both give the same bits. */
export function dequantizeSh(info, cluster) {
  const { stride } = info.meta;
  const { shMin, shStep } = info.quant;
  const out = new Float32Array(cluster.codes.length);
  for (let i = 0; i < out.length; ++i) {
    const r = i % stride;
    out[i] = shMin[r] + Math.fround(cluster.codes[i] * shStep[r]);
  }
  return out;
}

/** A glossy cluster's values, in single precision as the C++ reader computes them: weights
 * (basis per vertex, min + code * step) and specular (4 per vertex: F0 = code / 65535, the
 * parameter = code / 65535 * scale). */
export function dequantizeGlossy(info, cluster) {
  const g = info.glossy;
  const weights = new Float32Array(cluster.weightCodes.length);
  for (let i = 0; i < weights.length; ++i) {
    const k = i % g.basis;
    weights[i] = g.weightMin[k] + Math.fround(cluster.weightCodes[i] * g.weightStep[k]);
  }
  const specular = new Float32Array(cluster.specularCodes.length);
  for (let i = 0; i < specular.length; ++i)
    specular[i] = i % 4 < 3 ? cluster.specularCodes[i] / 65535 : (cluster.specularCodes[i] / 65535) * g.parameterScale;
  return { weights, specular };
}

// ---- whole files ----------------------------------------------------------------------------

/**
 * Checks and decodes a whole file in `prts verify`'s order: header and size, directory, every
 * chunk but the clusters and tiles, every chunk's CRC, every tile (into info.tiles), every cluster
 * (the first damaged one by index is reported), then the seams (SeamCheck). Returns { info,
 * clusters }; throws a PrtsError.
 */
export function readPrtsFile(bytes, draco) {
  if (bytes.length === 0) throw bad("empty file");
  const header = parseHeader(bytes);
  if (header.fileSize !== bytes.length)
    throw bad(
      `header: the file is ${bytes.length} bytes but its header says ${header.fileSize}` +
        (bytes.length < header.fileSize ? " (truncated)" : " (trailing bytes)"),
    );
  const info = newInfo(header, parseDirectoryChunk(header, bytes.subarray(HEADER_SIZE)));
  const framed = (e) => bytes.subarray(e.offset, e.offset + chunkSpan(e.size));
  for (const e of info.chunks)
    if (e.type !== CHUNK.GEOM && e.type !== CHUNK.TILE) readFixedChunk(e, checkFramedChunk(e, framed(e)), info);
  const payloads = info.chunks.map((e) => checkFramedChunk(e, framed(e)));
  for (const chunk of info.tileChunk) readTile(info.chunks[chunk], payloads[chunk], info);
  const clusters = info.clusterChunk.map((chunk, index) => decodeCluster(draco, info, index, payloads[chunk]));
  checkSeams(info, clusters);
  return { info, clusters };
}

// Whether x is a point of the grid origin + k step, up to float rounding over the grid's range.
function onGrid(x, origin, step, range) {
  const nearest = origin + Math.round((x - origin) / step) * step;
  return Math.abs(x - nearest) <= Math.max(1e-3 * step, 8 * 2 ** -23 * (Math.abs(origin) + range));
}

/**
 * What `prts verify` checks beyond reading: every decoded position lies on the file's one grid
 * (a cluster quantized on a grid of its own would open cracks at its seams), copies of a vertex
 * in two clusters (same position and normal bits, and texture coordinate and material in a
 * textured file) carry the same albedo and SH, and each cluster's decoded bounds are its table
 * row's. Clusters join one by one, in index order, so a stream checks each as it arrives; add()
 * throws a PrtsError naming the first failure.
 */
export class SeamCheck {
  constructor(info) {
    this.info = info;
    this.firstCopy = new Map(); // vertex identity -> [cluster, vertex, its SH, its albedo]
  }

  add(c) {
    const { quant, meta, materials } = this.info;
    const step = quant.positionStep;
    const { stride } = meta;
    const sh = dequantizeSh(this.info, c);
    const glossy = c.glossyCluster ? { cluster: c.glossyCluster, ...dequantizeGlossy(this.info, c) } : null;
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    const pos = new Uint32Array(c.positions.buffer, c.positions.byteOffset, c.positions.length);
    const nrm = new Uint32Array(c.normals.buffer, c.normals.byteOffset, c.normals.length);
    for (let v = 0; v < c.vertexCount; ++v) {
      for (let a = 0; a < 3; ++a) {
        const x = c.positions[3 * v + a];
        if (!onGrid(x, quant.positionOrigin[a], step, quant.positionRange))
          throw bad(`cluster ${c.index} vertex ${v}: position is off the file's quantization grid (seams would crack)`);
        lo[a] = Math.min(lo[a], x);
        hi[a] = Math.max(hi[a], x);
      }
      let key = `${pos[3 * v]},${pos[3 * v + 1]},${pos[3 * v + 2]},${nrm[3 * v]},${nrm[3 * v + 1]},${nrm[3 * v + 2]}`;
      if (c.uv) {
        for (let a = 0; a < 2; ++a)
          if (!onGrid(c.uv[2 * v + a], materials.uvOrigin[a], materials.uvStep, materials.uvRange))
            throw bad(`cluster ${c.index} vertex ${v}: texture coordinate is off the file's grid (seams would show)`);
        // The identity of a vertex includes what it shows (FORMAT.md, MATL).
        key += `,${c.uv[2 * v]},${c.uv[2 * v + 1]},${c.material[v]}`;
      }
      if (c.lightmapUv) key += `,${c.lightmapUv[2 * v]},${c.lightmapUv[2 * v + 1]}`;
      const seen = this.firstCopy.get(key);
      if (!seen) {
        this.firstCopy.set(key, [c.index, v, sh.subarray(v * stride, (v + 1) * stride), c.albedo.subarray(3 * v, 3 * v + 3), glossy]);
        continue;
      }
      const [oc, ow, otherSh, otherAlbedo, otherGlossy] = seen;
      if (oc === c.index) continue;
      let same = true;
      for (let k = 0; k < stride && same; ++k) same = Object.is(sh[v * stride + k], otherSh[k]);
      for (let k = 0; k < 3 && same; ++k) same = c.albedo[3 * v + k] === otherAlbedo[k];
      if (!same)
        throw bad(`cluster ${c.index} vertex ${v} and cluster ${oc} vertex ${ow}: the same seam vertex decodes to different SH or albedo`);
      if (glossy) {
        // Values, not codes, as the C++ reader compares them (a zero step maps every code to one value).
        const basis = this.info.glossy.basis;
        same = c.glossyCluster[v] === otherGlossy.cluster[ow];
        for (let k = 0; k < basis && same; ++k)
          same = Object.is(glossy.weights[basis * v + k], otherGlossy.weights[basis * ow + k]);
        for (let k = 0; k < 4 && same; ++k) same = Object.is(glossy.specular[4 * v + k], otherGlossy.specular[4 * ow + k]);
        if (!same)
          throw bad(
            `cluster ${c.index} vertex ${v} and cluster ${oc} vertex ${ow}: the same seam vertex decodes to a different glossy matrix or specular`,
          );
      }
    }
    const row = this.info.clusters[c.index];
    for (let a = 0; a < 3; ++a)
      if (lo[a] !== row.boundsLo[a] || hi[a] !== row.boundsHi[a])
        throw bad(`cluster ${c.index}: decoded bounds differ from the cluster table`);
  }
}

/** SeamCheck over a whole file's decoded clusters, in index order. */
export function checkSeams(info, clusters) {
  const check = new SeamCheck(info);
  for (const c of clusters) check.add(c);
}

// ---- streams --------------------------------------------------------------------------------

/**
 * Incremental reading from bytes as they arrive. push() takes a slice of any size and returns the
 * clusters whose chunks it completed, as [{ index, payload }] with the payload checked (CRC,
 * padding) but not decoded. `info` is set once header, directory, META, QUAN and CTAB are in.
 * Memory held: the bytes of the chunk not yet complete. The first invalid byte throws, and the
 * reader stays failed.
 */
export class PrtsStreamReader {
  constructor() {
    this.pending = new Uint8Array(0);
    this.pendingLength = 0;
    this.consumed = 0;
    this.header = null;
    this.chunks = null;
    this.nextChunk = 0;
    this.info = null; // set once the prefix is in
    this.failure = null;
    this.done = false;
  }

  /** Bytes received so far. */
  get received() {
    return this.consumed + this.pendingLength;
  }

  push(bytes) {
    if (this.failure) throw this.failure;
    try {
      if (this.header && this.received + bytes.length > this.header.fileSize)
        throw bad(`trailing bytes after the ${this.header.fileSize} bytes the header declares`);
      this.append(bytes);
      return this.advance();
    } catch (e) {
      this.failure = e;
      throw e;
    }
  }

  /** Declares the end of input; throws if the file is incomplete. */
  finish() {
    if (this.failure) throw this.failure;
    if (!this.done) {
      const have = this.received;
      this.failure = bad(
        `input ended after ${have} bytes` +
          (this.header ? ` of the ${this.header.fileSize} the header declares` : ", inside the header"),
      );
      throw this.failure;
    }
  }

  append(bytes) {
    const need = this.pendingLength + bytes.length;
    if (need > this.pending.length) {
      const grown = new Uint8Array(Math.max(need, 2 * this.pending.length, 4096));
      grown.set(this.pending.subarray(0, this.pendingLength));
      this.pending = grown;
    }
    this.pending.set(bytes, this.pendingLength);
    this.pendingLength = need;
  }

  drop(n) {
    this.pending.copyWithin(0, n, this.pendingLength);
    this.pendingLength -= n;
    this.consumed += n;
  }

  advance() {
    const out = [];
    for (;;) {
      const have = this.pending.subarray(0, this.pendingLength);
      if (!this.header) {
        if (have.length < HEADER_SIZE) return out;
        const header = parseHeader(have);
        if (!Number.isFinite(header.fileSize)) throw bad(`header: file size beyond 2^53 bytes`);
        this.header = header;
        this.drop(HEADER_SIZE);
      } else if (!this.chunks) {
        const need = CHUNK_HEADER_SIZE + alignUp(this.header.chunkCount * DIRECTORY_ENTRY_SIZE);
        if (have.length < CHUNK_HEADER_SIZE) return out;
        if (HEADER_SIZE + need > this.header.fileSize) throw bad("chunk 'PDIR' at byte 48: runs past the end of the file");
        if (have.length < need) return out;
        this.chunks = parseDirectoryChunk(this.header, have);
        this.partial = newInfo(this.header, this.chunks);
        this.drop(need);
      } else if (this.nextChunk < this.chunks.length) {
        const e = this.chunks[this.nextChunk];
        const need = chunkSpan(e.size);
        if (have.length < need) return out;
        const payload = checkFramedChunk(e, have.subarray(0, need));
        if (e.type === CHUNK.GEOM) {
          if (!this.info) throw bad(where(e) + "geometry before the cluster table");
          out.push({ index: e.index, payload: payload.slice() });
        } else if (e.type === CHUNK.TILE) {
          readTile(e, payload, this.partial);
        } else {
          readFixedChunk(e, payload, this.partial);
          // The prefix ends with CTAB, or with the material, glossy or lightmap table when they follow it.
          const extension = (type) => type === CHUNK.MATL || type === CHUNK.GLOS || type === CHUNK.LMAP;
          const inPrefix = e.type === CHUNK.CTAB || extension(e.type);
          if (inPrefix && !extension(this.chunks[this.nextChunk + 1]?.type)) this.info = this.partial;
        }
        this.drop(need);
        ++this.nextChunk;
      } else {
        if (this.pendingLength) throw bad(`trailing bytes after the end of the file at byte ${this.consumed}`);
        this.done = true;
        return out;
      }
    }
  }
}

/**
 * Reads a .prts from a ReadableStream of Uint8Array (a fetch() body), decoding each cluster as
 * soon as its chunk is in. Calls onInfo(info) once the prefix is in, onCluster(cluster, info,
 * { decodeMs }) per decoded cluster in index order, and onProgress(received, total) after every slice. Resolves
 * with the info when the file is complete; rejects with a PrtsError on the first bad byte or the
 * first cluster whose seams disagree with the clusters before it (SeamCheck).
 * Between clusters it yields to the event loop, so a page keeps drawing while a file arrives.
 */
export async function streamPrts(stream, draco, { onInfo, onCluster, onProgress, stallMs = 30000 } = {}) {
  const reader = new PrtsStreamReader();
  const source = stream.getReader();
  let announced = false;
  let seams = null;
  // A download that stops sending is reported, not waited on for ever.
  const read = () => {
    let timer;
    const stalled = new Promise((_, reject) => {
      timer = setTimeout(
        () => reject(bad(`the download stalled: no bytes for ${stallMs / 1000} s after byte ${reader.received}`)),
        stallMs,
      );
    });
    return Promise.race([source.read(), stalled]).finally(() => clearTimeout(timer));
  };
  try {
    for (;;) {
      const { value, done } = await read();
      if (done) break;
      const ready = reader.push(value);
      if (reader.info && !announced) {
        announced = true;
        onInfo?.(reader.info);
      }
      onProgress?.(reader.received, reader.header ? reader.header.fileSize : 0);
      for (const { index, payload } of ready) {
        const start = performance.now();
        const cluster = decodeCluster(draco, reader.info, index, payload);
        seams ??= new SeamCheck(reader.info);
        seams.add(cluster);
        onCluster?.(cluster, reader.info, { decodeMs: performance.now() - start });
        await new Promise((resolve) => setTimeout(resolve, 0));
      }
    }
    reader.finish();
  } catch (e) {
    source.cancel().catch(() => {});
    throw e;
  }
  return reader.info;
}

/** The file's provenance and statistics as objects (empty when absent or not JSON). */
export function describe(info) {
  const parse = (text) => {
    try {
      const v = JSON.parse(text);
      return v && typeof v === "object" ? v : {};
    } catch {
      return {};
    }
  };
  return { provenance: parse(info.meta.provenance), stats: parse(info.stats) };
}
