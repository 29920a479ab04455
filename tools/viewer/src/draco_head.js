// The head of a Draco mesh stream, checked before a decoder sees it. Draco sizes its buffers from
// the counts in its connectivity head before it checks them against anything, so a few kilobytes
// could ask for gigabytes; FORMAT.md therefore requires the counts the container promises. Layout
// (Draco bitstream 2.2): "DRACO", major, minor, encoder type (1: triangle mesh), method
// (0: sequential, 1: edgebreaker), u16 flags; edgebreaker then has one traversal-type byte. The
// connectivity head is LEB128 varints of at most 5 bytes:
//   sequential:  faces, points
//   edgebreaker: encoded vertices, faces, attribute connectivities (one byte), symbols, split symbols
const METADATA_FLAG = 0x8000;

function varint(bytes, at) {
  let value = 0;
  for (let i = 0; i < 5; ++i) {
    if (at.pos >= bytes.length) return null;
    const b = bytes[at.pos++];
    value += (b & 0x7f) * 2 ** (7 * i);
    if (!(b & 0x80)) return value % 2 ** 32;
  }
  return null;
}

/**
 * Empty string if `bytes` starts as a Draco 2.2 triangle mesh without metadata whose connectivity
 * head declares exactly `limits.faces` triangles and `limits.points` points (edgebreaker: at most
 * that many encoded vertices, symbols at most the faces, splits at most the symbols, at most
 * `limits.attributeConnectivities` attribute seam tables); else why not, in the C++ reader's words.
 */
export function checkDracoHead(bytes, limits) {
  const magic = [0x44, 0x52, 0x41, 0x43, 0x4f];
  if (bytes.length < 11 || !magic.every((b, i) => bytes[i] === b) || bytes[7] !== 1)
    return "not a Draco triangle mesh";
  const flags = bytes[9] | (bytes[10] << 8);
  if (flags & METADATA_FLAG) return "Draco stream with metadata, which this container never holds";
  if (flags & ~METADATA_FLAG) return `Draco stream with unknown flags ${flags}`;
  const method = bytes[8];
  if (method !== 0 && method !== 1) return `unknown Draco mesh method ${method}`;
  if (bytes[5] !== 2 || bytes[6] !== 2)
    return `Draco bitstream version ${bytes[5]}.${bytes[6]} (this reader knows 2.2)`;
  const at = { pos: 11 };
  const counts = (faces, vertices) =>
    `Draco stream declares ${vertices} vertices and ${faces} triangles; the cluster table says ${limits.points} and ${limits.faces}`;
  if (method === 0) {
    const faces = varint(bytes, at);
    const points = faces === null ? null : varint(bytes, at);
    if (points === null) return "truncated Draco connectivity header";
    if (faces !== limits.faces || points !== limits.points) return counts(faces, points);
    return "";
  }
  at.pos += 1; // the traversal type
  const vertices = varint(bytes, at);
  const faces = vertices === null ? null : varint(bytes, at);
  if (faces === null || at.pos >= bytes.length) return "truncated Draco connectivity header";
  const attributeData = bytes[at.pos++];
  const symbols = varint(bytes, at);
  const splits = symbols === null ? null : varint(bytes, at);
  if (splits === null) return "truncated Draco connectivity header";
  if (faces !== limits.faces || vertices > limits.points) return counts(faces, vertices);
  if (symbols > faces || splits > symbols || attributeData > limits.attributeConnectivities)
    return `Draco connectivity header declares ${symbols} symbols, ${splits} splits and ${attributeData} attribute connectivities for ${faces} triangles`;
  return "";
}
