"""Writes glbbot/meshes/parts.glb and parts.gltf (the same scene, the buffer as a data: URI)
with the Python standard library only, independently of the Rust glTF reader under test.

The scene (glTF, +Y up): node "base" at translation (0, 0.1, 0) holds a red 0.2 m cube
centred on it; its child "tab" at (0.15, 0, 0) holds a green 0.1 x 0.1 quad in its XY plane.
Run: python3 make_meshes.py
"""
import base64
import json
import struct

def cube(h):
    faces = [((1, 0, 0), (0, 1, 2)), ((-1, 0, 0), (0, 2, 1)), ((0, 1, 0), (1, 2, 0)),
             ((0, -1, 0), (1, 0, 2)), ((0, 0, 1), (2, 0, 1)), ((0, 0, -1), (2, 1, 0))]
    pos, nrm, idx = [], [], []
    for n, (a, b, c) in faces:
        axis = [i for i in range(3) if n[i] != 0][0]
        base = len(pos)
        for s, t in [(-1, -1), (1, -1), (1, 1), (-1, 1)]:
            p = [0.0, 0.0, 0.0]
            p[axis] = h * n[axis]
            others = [i for i in range(3) if i != axis]
            p[others[0]] = h * s
            p[others[1]] = h * t
            pos.append(p)
            nrm.append(list(map(float, n)))
        # Wind counter-clockwise seen from outside.
        u, v = [[1, 0, 0], [0, 1, 0], [0, 0, 1]][others[0]], [[1, 0, 0], [0, 1, 0], [0, 0, 1]][others[1]]
        cr = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        ccw = sum(cr[i] * n[i] for i in range(3)) > 0
        idx += [base, base + 1, base + 2, base, base + 2, base + 3] if ccw else [base, base + 2, base + 1, base, base + 3, base + 2]
    return pos, nrm, idx

def quad(h):
    pos = [[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]]
    return pos, [[0.0, 0.0, 1.0]] * 4, [0, 1, 2, 0, 2, 3]

blob = b""
views, accessors, meshes = [], [], []
def add(data, fmt, target):
    global blob
    while len(blob) % 4:
        blob += b"\0"
    raw = b"".join(struct.pack(fmt, *d) if isinstance(d, (list, tuple)) else struct.pack(fmt, d) for d in data)
    views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(raw), "target": target})
    blob += raw
    return len(views) - 1

for material, (pos, nrm, idx) in enumerate([cube(0.1), quad(0.05)]):
    pv = add(pos, "<3f", 34962)
    nv = add(nrm, "<3f", 34962)
    iv = add(idx, "<H", 34963)
    lo = [min(p[i] for p in pos) for i in range(3)]
    hi = [max(p[i] for p in pos) for i in range(3)]
    accessors += [
        {"bufferView": pv, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": lo, "max": hi},
        {"bufferView": nv, "componentType": 5126, "count": len(nrm), "type": "VEC3"},
        {"bufferView": iv, "componentType": 5123, "count": len(idx), "type": "SCALAR"},
    ]
    a = len(accessors) - 3
    meshes.append({"primitives": [{"attributes": {"POSITION": a, "NORMAL": a + 1}, "indices": a + 2, "material": material}]})
while len(blob) % 4:
    blob += b"\0"

doc = {
    "asset": {"version": "2.0", "generator": "acego-view tests/data make_meshes.py"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [
        {"name": "base", "mesh": 0, "translation": [0.0, 0.1, 0.0], "children": [1]},
        {"name": "tab", "mesh": 1, "translation": [0.15, 0.0, 0.0]},
    ],
    "meshes": meshes,
    "materials": [
        {"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.1, 0.1, 1.0]}},
        {"pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.8, 0.1, 1.0]}},
    ],
    "accessors": accessors,
    "bufferViews": views,
    "buffers": [{"byteLength": len(blob)}],
}

body = json.dumps(doc, separators=(",", ":")).encode()
while len(body) % 4:
    body += b" "
glb = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(body) + 8 + len(blob))
glb += struct.pack("<I4s", len(body), b"JSON") + body + struct.pack("<I4s", len(blob), b"BIN\0") + blob
open("glbbot/meshes/parts.glb", "wb").write(glb)

doc["buffers"] = [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}]
open("glbbot/meshes/parts.gltf", "w").write(json.dumps(doc, indent=1))
