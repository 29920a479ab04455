// A texel bake's lightmap (FORMAT.md, LMAP and TILE), written from the format document: the table,
// the tile codec's bounded decoding, and the whole map put together (the page's shader filters it:
// three_prts.js).
import { decompress } from "fzstd";

export const MAX_LIGHTMAP_SIZE = 16384;
export const MIN_TILE = 16;
export const MAX_TILE = 256;

export const tilesPerRow = (t) => Math.ceil(t.size / t.tile);

/** The texels tile number `number` covers: { x0, y0, width, height } (the last row and column cut short). */
export function tileRect(t, number) {
  const perRow = tilesPerRow(t);
  const x0 = (number % perRow) * t.tile;
  const y0 = Math.floor(number / perRow) * t.tile;
  return { x0, y0, width: Math.min(t.tile, t.size - x0), height: Math.min(t.tile, t.size - y0) };
}

/** LMAP's payload against META (`stride` ranges); `bad(what)` makes the error, prefixed by `at`. */
export function parseLightmap(r, at, stride, bad) {
  const t = { size: r.u32(), tile: r.u32(), bits: r.u32() };
  const codec = r.u32();
  t.charts = r.u32();
  t.utilisation = r.f32();
  t.stretch = r.f32();
  const ranges = r.u32();
  if (r.overrun) throw bad(`${at}shorter than its 32-byte head`);
  if (t.size < 1 || t.size > MAX_LIGHTMAP_SIZE) throw bad(`${at}a map of ${t.size} texels (1 to ${MAX_LIGHTMAP_SIZE})`);
  if (t.tile < MIN_TILE || t.tile > MAX_TILE || t.tile & (t.tile - 1))
    throw bad(`${at}tiles of ${t.tile} texels (a power of two from 16 to 256)`);
  if (t.bits < 1 || t.bits > 16) throw bad(`${at}${t.bits}-bit codes (1 to 16)`);
  if (codec !== 1) throw bad(`${at}tile codec ${codec} (1: zstd-compressed code planes)`);
  if (!Number.isFinite(t.utilisation) || !Number.isFinite(t.stretch)) throw bad(`${at}utilisation or stretch is not finite`);
  if (ranges !== stride) throw bad(`${at}${ranges} ranges; META's lmax and channels make ${stride}`);
  t.min = new Float32Array(stride);
  t.step = new Float32Array(stride);
  for (let k = 0; k < stride; ++k) {
    t.min[k] = r.f32();
    t.step[k] = r.f32();
    if (!Number.isFinite(t.min[k]) || !Number.isFinite(t.step[k]) || t.step[k] < 0)
      throw bad(`${at}range ${k} is not finite with a step >= 0`);
  }
  const count = r.u32();
  const most = tilesPerRow(t) ** 2;
  if (r.overrun || count > most || r.remaining !== 4 * count)
    throw bad(`${at}a list of ${count} tiles that the ${r.remaining} bytes left do not hold exactly (at most ${most} tiles)`);
  t.tiles = new Uint32Array(count);
  for (let k = 0; k < count; ++k) {
    t.tiles[k] = r.u32();
    if (t.tiles[k] >= most || (k && t.tiles[k] <= t.tiles[k - 1]))
      throw bad(`${at}tile ${k} is number ${t.tiles[k]} (numbers increase, below ${most})`);
  }
  return t;
}

// The frame's declared content size and its length in bytes (RFC 8878: frame header, blocks, the
// optional checksum), or null where the bytes are not one zstd frame; the content size is -1 when
// the frame does not declare it.
function zstdFrame(bytes) {
  if (bytes.length < 6 || bytes[0] !== 0x28 || bytes[1] !== 0xb5 || bytes[2] !== 0x2f || bytes[3] !== 0xfd) return null;
  const fhd = bytes[4];
  const fcsFlag = fhd >> 6, single = (fhd >> 5) & 1, checksum = (fhd >> 2) & 1, dictFlag = fhd & 3;
  if (fhd & 0x08) return null;  // the reserved bit
  let at = 5 + (single ? 0 : 1) + [0, 1, 2, 4][dictFlag];
  const fcsBytes = [single ? 1 : 0, 2, 4, 8][fcsFlag];
  if (at + fcsBytes > bytes.length) return null;
  let size = -1;
  if (fcsBytes) {
    size = 0;
    for (let i = fcsBytes - 1; i >= 0; --i) size = size * 256 + bytes[at + i];
    if (fcsBytes === 2) size += 256;
  }
  at += fcsBytes;
  for (;;) {
    if (at + 3 > bytes.length) return { size, length: Infinity };
    const head = bytes[at] | (bytes[at + 1] << 8) | (bytes[at + 2] << 16);
    const last = head & 1, type = (head >> 1) & 3, blockSize = head >> 3;
    if (type === 3) return null;
    at += 3 + (type === 1 ? 1 : blockSize);
    if (last) break;
  }
  return { size, length: at + (checksum ? 4 : 0) };
}

/**
 * Decodes TILE chunk `index` (tile number t.tiles[index]) of table `t` with `stride` ranges: { index,
 * x0, y0, width, height, texels (Float32Array, stride per texel, row-major) }. Checks as FORMAT.md's
 * TILE says before it allocates; throws bad(at + what).
 */
export function decodeTile(payload, t, stride, index, at, bad) {
  const { x0, y0, width, height } = tileRect(t, t.tiles[index]);
  const texels = width * height;
  const wide = t.bits > 8;
  const expected = stride * texels * (wide ? 2 : 1);
  const frame = zstdFrame(payload);
  if (!frame || frame.size < 0) throw bad(`${at}not a zstd frame that declares its size`);
  if (frame.size !== expected)
    throw bad(
      `${at}the zstd frame holds ${frame.size} bytes; a tile of ${width} x ${height} texels of ${stride} ${t.bits}-bit codes takes ${expected}`,
    );
  if (frame.length !== payload.length) throw bad(`${at}bytes after the zstd frame, or a truncated frame`);
  let planes;
  try {
    planes = decompress(payload, new Uint8Array(expected));
  } catch (e) {
    throw bad(`${at}the zstd frame does not decode: ${e.message ?? e}`);
  }
  if (planes.length !== expected) throw bad(`${at}the zstd frame does not decode: short`);
  const most = 2 ** t.bits - 1;
  const out = new Float32Array(texels * stride);
  const codes = new Uint16Array(texels);
  for (let r = 0; r < stride; ++r) {
    const low = r * texels * (wide ? 2 : 1);
    const high = low + texels;
    for (let x = 0; x < texels; ++x) {
      const i = x % width;
      const predicted = i > 0 ? codes[x - 1] : x >= width ? codes[x - width] : 0;
      const delta = planes[low + x] | (wide ? planes[high + x] << 8 : 0);
      codes[x] = wide ? (predicted + delta) & 0xffff : (predicted + delta) & 0xff;
      if (codes[x] > most)
        throw bad(`${at}texel (${x0 + i}, ${y0 + Math.floor(x / width)}): code ${codes[x]} of range ${r} is above ${most}`);
      out[x * stride + r] = Math.fround(t.min[r] + Math.fround(codes[x] * t.step[r]));
    }
  }
  return { index, x0, y0, width, height, texels: out };
}

/** The whole map, t.size^2 texels of `stride` floats, every decoded tile placed (absent ones 0). */
export function assembleLightmap(t, stride, tiles) {
  const map = new Float32Array(t.size * t.size * stride);
  for (const tile of tiles)
    for (let j = 0; j < tile.height; ++j)
      map.set(tile.texels.subarray(j * tile.width * stride, (j + 1) * tile.width * stride), ((tile.y0 + j) * t.size + tile.x0) * stride);
  return map;
}
