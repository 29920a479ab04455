"""Writes hostile variants of a valid .glb (argv[1]) and of a valid Draco-compressed .glb (argv[2])
into the current directory, one per case, for cli.sh's hostile_gltf case: each must be refused
with exit 2, never crash the loader."""
import json, struct, sys


def read(path):
    data = open(path, "rb").read()
    chunks, at = [], 12
    while at + 8 <= len(data):
        length, kind = struct.unpack_from("<II", data, at)
        chunks.append([kind, bytearray(data[at + 8:at + 8 + length])])
        at += 8 + length
    return json.loads(chunks[0][1]), (chunks[1][1] if len(chunks) > 1 else bytearray())


def write(path, doc, binary):
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary = bytes(binary) + b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    if binary:
        body += struct.pack("<II", len(binary), 0x004E4942) + binary
    open(path, "wb").write(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)


def case(name, edit):
    d, b = json.loads(json.dumps(doc)), bytearray(binary)
    edit(d, b)
    write(name + ".glb", d, b)


# The Draco payload is decoded inside the reader's JSON parse, by attribute id and accessor count.
doc, binary = read(sys.argv[2])
prim = doc["meshes"][0]["primitives"][0]
draco = prim["extensions"]["KHR_draco_mesh_compression"]["attributes"]
case("draco_missing_id", lambda d, b: d["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]
     ["attributes"].update(NORMAL=7))
case("draco_huge_counts", lambda d, b: [d["accessors"][prim["indices"]].update(count=3 << 28)] +
     [d["accessors"][a].update(count=1 << 28) for a in prim["attributes"].values()])
case("draco_components", lambda d, b: d["accessors"][prim["attributes"]["NORMAL"]].update(type="VEC2"))
case("draco_shared_view", lambda d, b: d["meshes"][0]["primitives"].append(
    dict(json.loads(json.dumps(prim)), indices=len(d["accessors"]) - 1)))

doc, binary = read(sys.argv[1])
prim = doc["meshes"][0]["primitives"][0]


def index_past_vertices(d, b):
    acc = d["accessors"][d["meshes"][0]["primitives"][0]["indices"]]
    view = d["bufferViews"][acc["bufferView"]]
    at = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    size = {5121: 1, 5123: 2, 5125: 4}[acc["componentType"]]
    b[at:at + size] = (0xFFFF if size > 1 else 0xFF).to_bytes(size, "little")


case("index_past_vertices", index_past_vertices)
case("huge_count", lambda d, b: d["accessors"][prim["attributes"]["POSITION"]].update(count=1 << 30))
case("huge_view_offset", lambda d, b: d["bufferViews"][0].update(byteOffset=1 << 40))
case("buffer_past_end", lambda d, b: d["bufferViews"][0].update(buffer=7))
case("own_child", lambda d, b: d["nodes"][0].update(children=[0]))
case("cycle", lambda d, b: (d["nodes"].append({"children": [0]}), d["nodes"][0].update(children=[len(d["nodes"]) - 1])))
case("deleted_nodes", lambda d, b: d.update(nodes=[]))
case("accessor_past_end", lambda d, b: d["meshes"][0]["primitives"][0]["attributes"].update(POSITION=999))
case("short_bin", lambda d, b: d["buffers"][0].update(byteLength=len(b) * 4))

# A .gltf with an embedded base64 buffer whose indices run past its vertices (exit 0 before), the same
# file valid, and one whose buffer uri names a FIFO that cli.sh makes (a hang before).
pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 0, 1)


def gltf(name, indices, uri=None):
    data = pos + struct.pack("<3H", *indices) + b"\0\0"
    import base64
    d = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
         "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
         "buffers": [{"byteLength": len(data),
                      "uri": uri or "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
         "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
         "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                        "min": [0, 0, 0], "max": [1, 0, 1]},
                       {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]}
    open(name + ".gltf", "w").write(json.dumps(d))


gltf("indices_out_of_range", (0, 1, 9))
gltf("valid_embedded", (0, 1, 2))
gltf("fifo_buffer", (0, 1, 2), uri="pipe.bin")
