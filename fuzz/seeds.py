#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpora (fuzz/corpus/TARGET/) from the shared LeRobot data,
the shared robots and the repository's own test files. Multi-file inputs are framed as
little-endian u32 length + bytes per part (fuzz/src/lib.rs). Standard library only."""
import hashlib, io, os, struct, sys, zipfile

here = os.path.dirname(os.path.abspath(__file__))
repo = os.path.dirname(here)
shared = os.path.join(os.path.dirname(repo), "shared", "data")
corpus = os.path.join(here, "corpus")
if not os.path.isdir(shared):
    sys.exit(f"seeds: {shared} is absent (the fuzz seeds come from the shared data)")


def read(*p):
    with open(os.path.join(*p), "rb") as f:
        return f.read()


def frame(*parts):
    return b"".join(struct.pack("<I", len(p)) + p for p in parts)


def seed(target, data):
    d = os.path.join(corpus, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, hashlib.sha1(data).hexdigest()), "wb") as f:
        f.write(data)


v21 = os.path.join(shared, "lerobot", "synthetic_bimanual_v21")
v30 = os.path.join(shared, "lerobot", "synthetic_bimanual_v30")
v30_episodes = read(v30, "meta/episodes/chunk-000/file-000.parquet")
seed("info_json", frame(read(v21, "meta/info.json"), read(v21, "meta/episodes.jsonl")))
seed("info_json", frame(read(v30, "meta/info.json"), v30_episodes))
seed("parquet_episode", frame(read(v21, "meta/info.json"), read(v21, "meta/episodes.jsonl"),
                              read(v21, "data/chunk-000/episode_000000.parquet")))
seed("parquet_episode", frame(read(v30, "meta/info.json"), v30_episodes,
                              read(v30, "data/chunk-000/file-000.parquet")))

for root, _, files in os.walk(os.path.join(shared, "lerobot")):
    for f in files:
        # Small files only: each execution parses the whole input.
        if f.endswith(".mp4") and os.path.getsize(os.path.join(root, f)) < 512 * 1024:
            seed("mp4", read(root, f))
for f in os.listdir(os.path.join(repo, "loaders/tests/data")):
    if f.endswith(".mp4"):
        seed("mp4", read(repo, "loaders/tests/data", f))

# The demo's mixture as the demo writes it, and variants with every optional table.
demo = read(repo, "loaders/src/demo/mod.rs").decode()
start = demo.index("[[source]]")
text = demo[start:demo.index('"#', start)]
seed("mixture_toml", text.encode())
seed("mixture_toml", (text + """
[chunking]
target_s = 2.0
[qc.source.robot_demo]
spike_sigma = 4.0
[[source]]
name = "r"
kind = "robot"
path = "r"
robot = "r"
[source.camera]
key = "cam"
convention = "opengl"
fx = 100.0
fy = 100.0
cx = 50.0
cy = 50.0
distortion = { model = "opencv", coefficients = [0.1, 0.01, 0.0, 0.0, 0.0] }
[source.camera.extrinsic]
parent = "a"
xyz = [0.0, 0.0, 1.0]
quat_xyzw = [0.0, 0.0, 0.0, 1.0]
[source.gripper]
closed_m = 0.0
open_m = 0.08
[robots.r]
urdf = "robots/r.urdf"
""").encode())

for root, _, files in os.walk(os.path.join(shared, "urdf")):
    meshes = sorted(f for f in files if f.lower().endswith((".stl", ".obj", ".dae")))
    for f in files:
        if f.endswith(".urdf"):
            for mesh in meshes[:2] or [None]:
                seed("urdf_mesh", frame(read(root, f), read(root, mesh) if mesh else b""))
glb = os.path.join(repo, "loaders/tests/data/glb_robot/glbbot")
for root, _, files in os.walk(glb):
    urdfs = [read(root, f) for f in files if f.endswith(".urdf")]
    for f in files:
        if f.endswith((".glb", ".gltf")):
            for u in urdfs or [b""]:
                seed("urdf_mesh", frame(u, read(root, f)))

for method in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", method) as z:
        for root, _, files in os.walk(v21):
            for f in files:
                if not f.endswith(".mp4"):
                    p = os.path.join(root, f)
                    z.write(p, os.path.join("v21", os.path.relpath(p, v21)))
    seed("zip", buf.getvalue())
buf = io.BytesIO()
with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
    z.writestr("a/meta/info.json", read(v21, "meta/info.json"))
    z.writestr("a/empty", b"")
seed("zip", buf.getvalue())

for t in sorted(os.listdir(corpus)):
    print(f"seeds: {t}: {len(os.listdir(os.path.join(corpus, t)))} files")
