#!/usr/bin/env python3
"""Seed corpora for the fuzz targets, written into OUT_DIR/{gltf,obj,cli}/ (never the repo).

gltf: every shipped scene (assets/scenes/*/*.gltf) and the shared real glTF scenes, each
      shrunk to at most SHRINK elements per accessor so that the seeds stay small, with its
      buffer embedded (a .gltf with a data: URI) and as a .glb; images become one tiny
      embedded PNG, so the image path is exercised without reading files.
obj:  the shared OBJ scenes and tests/data/obj, each followed by a NUL byte and its MTL
      (the fuzz_obj input format), the big ones cut to their first lines.
cli:  real command lines, one word per line.

usage: make_seeds.py REPO_ROOT SHARED_DIR OUT_DIR
"""
import base64
import glob
import json
import os
import struct
import sys
import zlib

SHRINK = 48          # elements kept per accessor
MAX_OBJ_BYTES = 16384

COMPONENT_BYTES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
TYPE_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


def tiny_png():
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    raw = b"\x00\xff\x00\x00\x00\x00\xff" + b"\x00\x00\x00\xff\xff\xff\xff"  # 2x2 RGB
    ihdr = struct.pack(">IIBBBBB", 2, 2, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def shrink(doc, buffers):
    """A copy of doc whose accessors hold at most SHRINK elements each, tightly packed in one new buffer."""
    doc = json.loads(json.dumps(doc))
    index_accessors = set()
    for mesh in doc.get("meshes", []):
        for prim in mesh.get("primitives", []):
            if "indices" in prim:
                index_accessors.add(prim["indices"])
    out = bytearray()
    views = []
    for i, acc in enumerate(doc.get("accessors", [])):
        if "bufferView" not in acc:
            continue
        view = doc["bufferViews"][acc["bufferView"]]
        data = buffers[view.get("buffer", 0)]
        element = COMPONENT_BYTES[acc["componentType"]] * TYPE_COMPONENTS[acc["type"]]
        stride = view.get("byteStride", element)
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        count = min(acc["count"], SHRINK)
        if i in index_accessors:
            count -= count % 3
        packed = bytearray()
        for k in range(count):
            packed += data[start + k * stride:start + k * stride + element]
        if i in index_accessors:
            fmt = {1: "B", 2: "H", 4: "I"}[element]
            values = struct.unpack("<%d%s" % (count, fmt), bytes(packed))
            packed = bytearray(struct.pack("<%d%s" % (count, fmt), *[v % SHRINK for v in values]))
        while len(out) % 4:
            out.append(0)
        views.append({"buffer": 0, "byteOffset": len(out), "byteLength": max(len(packed), 1)})
        out += packed if packed else b"\x00"
        acc["bufferView"] = len(views) - 1
        acc["count"] = count
        acc.pop("byteOffset", None)
        acc.pop("min", None)
        acc.pop("max", None)
    while len(out) % 4:
        out.append(0)
    doc["bufferViews"] = views
    doc["buffers"] = [{"byteLength": len(out)}]
    png = "data:image/png;base64," + base64.b64encode(tiny_png()).decode()
    for image in doc.get("images", []):
        image.pop("bufferView", None)
        image["uri"] = png
        image["mimeType"] = "image/png"
    return doc, bytes(out)


def glb(doc, binary):
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    binary += b"\x00" * (-len(binary) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(binary), 0x004E4942) + binary
    return b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body


def read_glb(path):
    data = open(path, "rb").read()
    json_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + json_len])
    bin_start = 20 + json_len
    binary = b""
    if bin_start + 8 <= len(data):
        bin_len = struct.unpack_from("<I", data, bin_start)[0]
        binary = data[bin_start + 8:bin_start + 8 + bin_len]
    return doc, [binary]


def gltf_seeds(root, shared, out):
    os.makedirs(out, exist_ok=True)
    sources = sorted(glob.glob(os.path.join(root, "assets/scenes/*/*.gltf")))
    sources += sorted(glob.glob(os.path.join(shared, "scenes/*/*.gltf")))
    sources += sorted(glob.glob(os.path.join(shared, "scenes/*/*.glb")))
    n = 0
    for path in sources:
        try:
            if path.endswith(".glb"):
                doc, buffers = read_glb(path)
            else:
                doc = json.load(open(path))
                folder = os.path.dirname(path)
                buffers = []
                for b in doc.get("buffers", []):
                    uri = b.get("uri", "")
                    if uri.startswith("data:"):
                        buffers.append(base64.b64decode(uri.split(",", 1)[1]))
                    else:
                        buffers.append(open(os.path.join(folder, uri), "rb").read())
            small, binary = shrink(doc, buffers)
        except (OSError, KeyError, ValueError, struct.error) as e:
            print("make_seeds: skipped %s (%s)" % (path, e), file=sys.stderr)
            continue
        name = os.path.splitext(os.path.basename(path))[0]
        embedded = json.loads(json.dumps(small))
        embedded["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(binary).decode()
        with open(os.path.join(out, name + ".gltf"), "w") as f:
            json.dump(embedded, f, separators=(",", ":"))
        with open(os.path.join(out, name + ".glb"), "wb") as f:
            f.write(glb(small, binary))
        n += 2
    return n


def obj_seeds(root, shared, out):
    os.makedirs(out, exist_ok=True)
    sources = sorted(glob.glob(os.path.join(shared, "scenes/*/*.obj"))) + sorted(glob.glob(os.path.join(root, "tests/data/obj/*.obj")))
    n = 0
    for path in sources:
        text = open(path, "rb").read()
        if len(text) > MAX_OBJ_BYTES:
            text = text[:MAX_OBJ_BYTES]
            text = text[:text.rfind(b"\n") + 1]
        mtl = None
        for line in text.splitlines():
            if line.startswith(b"mtllib"):
                parts = line.split(None, 1)
                if len(parts) < 2:
                    continue
                candidate = os.path.join(os.path.dirname(path), parts[1].strip().decode(errors="replace"))
                if os.path.isfile(candidate):
                    mtl = open(candidate, "rb").read()[:MAX_OBJ_BYTES]
                break
        name = os.path.basename(os.path.dirname(path)) + "-" + os.path.splitext(os.path.basename(path))[0]
        with open(os.path.join(out, name + ".objmtl"), "wb") as f:
            f.write(text + (b"\x00" + mtl if mtl is not None else b""))
        n += 1
    return n


CLI_LINES = [
    "render scene.gltf --spp 256 --fstop 1.4 --focus 2.5 --png -o out.exr",
    "render scene.gltf --method fourier --target-error 0.1 --bounces 0 --png -o out.exr",
    "render scene.glb --method adaptive-lens --time-budget 2 --pilot-spp 8 --max-spp 64 -o a.exr",
    "render scene.obj --method blur --spp 4 --max-blur-radius 16 --aperture 0.05 --blades 6 --blade-rotation 15 -o b.exr",
    "render scene.gltf --width 320 --height 240 --focus-at 160,120 --seed 7 --threads 2 --stats s.json -o c.exr",
    "render scene.gltf --reference ref.exr --report r.csv --quiet --camera 0 -o d.exr",
    "render scene.gltf --method fourier --ray-budget 1000000 --grid 4 --max-image-spp 4 --max-lens-spp 256 -o e.exr",
    "render --help",
    "analyze scene.gltf -o maps.exr --grid 4 --max-image-spp 4 --max-lens-spp 256 --target-error 0.05 --png --stats a.json",
    "compare scene.gltf --width 160 --height 120 --time-budget 3.5 --reference-spp 4096 --methods stratified,fourier -o dir",
    "compare scene.gltf --no-cache --no-plots --cache-dir c --bounces 1 --seed 3 --threads 1 -o dir",
    "info scene.gltf --camera cam --width 320 --fstop=2.8",
]


def cli_seeds(out):
    os.makedirs(out, exist_ok=True)
    for i, line in enumerate(CLI_LINES):
        with open(os.path.join(out, "line%02d" % i), "w") as f:
            f.write("\n".join(line.split()))
    return len(CLI_LINES)


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    root, shared, out = sys.argv[1:]
    counts = (gltf_seeds(root, shared, os.path.join(out, "gltf")), obj_seeds(root, shared, os.path.join(out, "obj")),
              cli_seeds(os.path.join(out, "cli")))
    print("make_seeds: %d glTF/GLB, %d OBJ+MTL, %d command lines in %s" % (counts + (out,)))


if __name__ == "__main__":
    main()
