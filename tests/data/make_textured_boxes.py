#!/usr/bin/env python3
"""Writes textured-boxes.glb (tests/data): a unit cube under a 32x32 checker texture (magnified, not minified, in the tests' pictures), repeated twice
across each face, with a red cell in the image's top-left corner (so a flipped or mirrored lookup
shows), beside a small box of a plain orange material. Python's standard library only."""
import json
import struct
import zlib
from pathlib import Path


def png(width, height, rgb_rows):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    raw = b"".join(b"\0" + bytes(row) for row in rgb_rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def checker():
    rows = []
    for y in range(32):
        row = []
        for x in range(32):
            cx, cy = x // 8, y // 8
            colour = (230, 220, 190) if (cx + cy) % 2 == 0 else (30, 90, 100)
            if cx == 0 and cy == 0:
                colour = (200, 30, 30)
            row += colour
        rows.append(row)
    return png(32, 32, rows)


def box(centre, size, uv_scale):
    """24 vertices (4 per face, outward normals), 36 indices counter-clockwise from outside."""
    faces = [((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
             ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
             ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0))]
    positions, normals, uvs, indices = [], [], [], []
    for n, u, v in faces:
        base = len(positions) // 3
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            for a in range(3):
                positions.append(centre[a] + size / 2 * (n[a] + su * u[a] + sv * v[a]))
            normals += n
            # glTF's texture space: (0, 0) is the image's top-left, v grows downwards.
            uvs += [(su + 1) / 2 * uv_scale, (1 - sv) / 2 * uv_scale]
        indices += [base, base + 1, base + 2, base, base + 2, base + 3]
    return positions, normals, uvs, indices


def main():
    out = Path(__file__).with_name("textured-boxes.glb")
    bin_ = bytearray()
    views, accessors = [], []

    def add(data, fmt, count, kind, target=None, extra=None):
        while len(bin_) % 4:
            bin_.append(0)
        blob = struct.pack("<%d%s" % (len(data), fmt), *data)
        view = {"buffer": 0, "byteOffset": len(bin_), "byteLength": len(blob)}
        if target:
            view["target"] = target
        views.append(view)
        bin_.extend(blob)
        if kind is None:
            return len(views) - 1
        accessor = {"bufferView": len(views) - 1, "componentType": 5126 if fmt == "f" else 5125,
                    "count": count, "type": kind}
        accessor.update(extra or {})
        accessors.append(accessor)
        return len(accessors) - 1

    primitives = []
    for material, (centre, size, uv_scale) in enumerate((((0, 0.5, 0), 1.0, 2.0), ((1.1, 0.2, 0.3), 0.4, 1.0))):
        p, n, t, i = box(centre, size, uv_scale)
        lo = [min(p[a::3]) for a in range(3)]
        hi = [max(p[a::3]) for a in range(3)]
        primitives.append({"attributes": {"POSITION": add(p, "f", 24, "VEC3", 34962, {"min": lo, "max": hi}),
                                          "NORMAL": add(n, "f", 24, "VEC3", 34962),
                                          "TEXCOORD_0": add(t, "f", 24, "VEC2", 34962)},
                           "indices": add(i, "I", 36, "SCALAR", 34963), "material": material})
    image = checker()
    while len(bin_) % 4:
        bin_.append(0)
    views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(image)})
    bin_.extend(image)
    gltf = {
        "asset": {"version": "2.0", "generator": "tests/data/make_textured_boxes.py"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "name": "boxes"}],
        "meshes": [{"primitives": primitives}],
        "materials": [{"name": "checker", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                                                   "metallicFactor": 0}},
                      {"name": "orange", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.3, 0.1, 1],
                                                                  "metallicFactor": 0}}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"wrapS": 10497, "wrapT": 10497}],
        "images": [{"bufferView": len(views) - 1, "mimeType": "image/png", "name": "checker"}],
        "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(bin_)}],
    }
    while len(bin_) % 4:
        bin_.append(0)
    gltf["buffers"][0]["byteLength"] = len(bin_)
    text = json.dumps(gltf, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    glb = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(bin_))
    glb += struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(bin_), 0x004E4942) + bin_
    out.write_bytes(glb)


if __name__ == "__main__":
    main()
