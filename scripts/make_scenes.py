#!/usr/bin/env python3
"""Writes fdof's built-in glTF 2.0 scenes (cubes, snooker, kitchen, default).

Python 3 standard library only, so anyone can regenerate the scenes without a toolchain.
Everything is procedural and seeded: running it twice gives byte-identical files, and
`--check` proves the committed output matches the script (see docs/scenes.md).

Usage:
  python3 scripts/make_scenes.py               # writes assets/scenes/<name>/
  python3 scripts/make_scenes.py --check       # exit 1 and list files if the committed output differs
  python3 scripts/make_scenes.py --out DIR     # another output root
  python3 scripts/make_scenes.py --preview DIR # also rasterise each written scene from its camera

Units: metres, radians. Light values are radiometric as the renderer uses them (docs/scenes.md).
"""
import argparse
import array
import json
import math
import os
import random
import shutil
import struct
import sys
import tempfile
import zlib

GENERATOR = "fdof scripts/make_scenes.py"
SCENE_NAMES = ("cubes", "snooker", "kitchen", "default")

# Every scene is framed for this image height when choosing f-stops (640x480, 4:3).
DESIGN_HEIGHT_PX = 480
ASPECT = 1.3333
SENSOR_HALF_HEIGHT_M = 0.012


# ----------------------------------------------------------------------------------------------
# Small vector helpers (tuples of 3 floats).

def vadd(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def vsub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def vmul(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def vdot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def vcross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def vlen(a):
    return math.sqrt(vdot(a, a))


def vnorm(a):
    length = vlen(a)
    return (a[0] / length, a[1] / length, a[2] / length) if length > 0.0 else (0.0, 0.0, 0.0)


def vlerp(a, b, t):
    return (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t)


def quat_axis_angle(axis, angle_rad):
    """Unit quaternion [x, y, z, w] (glTF order)."""
    ax = vnorm(axis)
    s = math.sin(angle_rad * 0.5)
    return [ax[0] * s, ax[1] * s, ax[2] * s, math.cos(angle_rad * 0.5)]


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz]


def quat_from_basis(x_axis, y_axis, z_axis):
    """Quaternion of the rotation whose matrix columns are the three unit axes."""
    m00, m10, m20 = x_axis
    m01, m11, m21 = y_axis
    m02, m12, m22 = z_axis
    trace = m00 + m11 + m22
    if trace > 0.0:
        s = math.sqrt(trace + 1.0) * 2.0
        q = [(m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s]
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2.0
        q = [0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s]
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2.0
        q = [(m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s]
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2.0
        q = [(m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s]
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


def look_at_basis(eye, target, up=(0.0, 1.0, 0.0)):
    """Camera axes (right, up, back) so that local -Z looks from eye at target, +Y up."""
    forward = vnorm(vsub(target, eye))
    right = vnorm(vcross(forward, up))
    cam_up = vcross(right, forward)
    return right, cam_up, vmul(forward, -1.0)


def quat_look(direction, up=(0.0, 1.0, 0.0)):
    """Rotation taking local -Z to `direction` (lights, spots, emissive quads facing -Z)."""
    right, cam_up, back = look_at_basis((0.0, 0.0, 0.0), direction, up)
    return quat_from_basis(right, cam_up, back)


def r6(x):
    """Rounds JSON numbers to micrometres / 1e-6 so the text stays readable and stable."""
    v = round(x, 6)
    return 0.0 if v == 0.0 else v


# ----------------------------------------------------------------------------------------------
# PNG (8-bit RGB), written with zlib + struct. Filter per row: the cheapest of None/Sub/Up by the
# usual minimum-sum-of-absolute-differences heuristic; rows are filtered as big integers with a
# SIMD-within-a-register byte subtraction because a Python loop per byte is too slow at 1024^2.

_ABS_COST = [min(v, 256 - v) for v in range(256)]


def _bytewise_sub(x_bytes, y_bytes):
    n = len(x_bytes)
    hi = int.from_bytes(b"\x80" * n, "big")
    lo = int.from_bytes(b"\x7f" * n, "big")
    full = int.from_bytes(b"\xff" * n, "big")
    x = int.from_bytes(x_bytes, "big")
    y = int.from_bytes(y_bytes, "big")
    z = ((x | hi) - (y & lo)) ^ ((x ^ y ^ full) & hi)
    return z.to_bytes(n, "big")


def png_encode(width, height, rgb):
    """rgb: bytes of length width*height*3, rows top to bottom."""
    stride = width * 3
    assert len(rgb) == stride * height
    out = bytearray()
    prev = bytes(stride)
    for y in range(height):
        row = rgb[y * stride:(y + 1) * stride]
        left = bytes(3) + row[:-3]
        candidates = (row, _bytewise_sub(row, left), _bytewise_sub(row, prev))
        best = 0
        best_cost = None
        for kind, data in enumerate(candidates):
            cost = sum(map(_ABS_COST.__getitem__, data))
            if best_cost is None or cost < best_cost:
                best, best_cost = kind, cost
        out.append(best)
        out += candidates[best]
        prev = row

    def chunk(tag, data):
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(bytes(out), 9)) + chunk(b"IEND", b""))


def png_decode(data):
    """Decoder for the 8-bit RGB PNGs this script writes (used by --preview)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos = 8
    idat = bytearray()
    width = height = 0
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        tag = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if tag == b"IHDR":
            width, height, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype == 2
        elif tag == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(bytes(idat))
    stride = width * 3
    out = bytearray(stride * height)
    prev = bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if kind == 1:
            for i in range(3, stride):
                line[i] = (line[i] + line[i - 3]) & 255
        elif kind == 2:
            line = bytearray((a + b) & 255 for a, b in zip(line, prev))
        elif kind == 3:
            for i in range(stride):
                left = line[i - 3] if i >= 3 else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif kind == 4:
            for i in range(stride):
                a = line[i - 3] if i >= 3 else 0
                b = prev[i]
                c = prev[i - 3] if i >= 3 else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        out[y * stride:(y + 1) * stride] = line
        prev = line
    return width, height, bytes(out)


# ----------------------------------------------------------------------------------------------
# Procedural textures. A Tex holds sRGB-encoded values in [0,1] (baseColor textures are sRGB per
# the glTF spec; metallic-roughness textures are linear and built the same way).

class Tex:
    def __init__(self, width, height):
        self.w = width
        self.h = height
        n = width * height
        self.r = [0.0] * n
        self.g = [0.0] * n
        self.b = [0.0] * n

    def set(self, i, c):
        self.r[i], self.g[i], self.b[i] = c

    def png(self):
        def q(v):
            return 0 if v <= 0.0 else (255 if v >= 1.0 else int(v * 255.0 + 0.5))
        inter = bytearray(self.w * self.h * 3)
        inter[0::3] = bytes(map(q, self.r))
        inter[1::3] = bytes(map(q, self.g))
        inter[2::3] = bytes(map(q, self.b))
        return png_encode(self.w, self.h, bytes(inter))


def value_noise(rng, width, height, cells_x, cells_y):
    """Tileable value noise in [0,1], smoothstep-interpolated lattice of cells_x by cells_y."""
    lattice = [[rng.random() for _ in range(cells_x)] for _ in range(cells_y)]
    x0s, x1s, wxs = [], [], []
    for x in range(width):
        fx = x * cells_x / width
        i = int(math.floor(fx))
        t = fx - i
        x0s.append(i % cells_x)
        x1s.append((i + 1) % cells_x)
        wxs.append(t * t * (3.0 - 2.0 * t))
    out = []
    for y in range(height):
        fy = y * cells_y / height
        j = int(math.floor(fy))
        t = fy - j
        t = t * t * (3.0 - 2.0 * t)
        r0 = lattice[j % cells_y]
        r1 = lattice[(j + 1) % cells_y]
        row = [a + (b - a) * t for a, b in zip(r0, r1)]
        out.extend([row[a] + (row[b] - row[a]) * w for a, b, w in zip(x0s, x1s, wxs)])
    return out


def fbm(rng, width, height, cells, octaves, gain=0.5, aspect_cells_y=None):
    """Tileable fractal sum of value noise, normalised to [0,1]."""
    total = [0.0] * (width * height)
    amp = 1.0
    amp_sum = 0.0
    cy = aspect_cells_y if aspect_cells_y else cells
    cx = cells
    for _ in range(octaves):
        layer = value_noise(rng, width, height, cx, cy)
        total = [t + amp * v for t, v in zip(total, layer)]
        amp_sum += amp
        amp *= gain
        cx *= 2
        cy *= 2
    return [t / amp_sum for t in total]


def mix3(a, b, t):
    return (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t)


def clamp01(v):
    return 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)


def smoothstep(e0, e1, x):
    t = clamp01((x - e0) / (e1 - e0))
    return t * t * (3.0 - 2.0 * t)


def tex_checker(size, n, c1, c2, rng=None, grain=0.0):
    """n x n checkerboard; optional low-amplitude grain so it is not a pure two-level image."""
    tex = Tex(size, size)
    noise = fbm(rng, size, size, 8, 4) if (rng and grain > 0.0) else None
    cell = size // n
    for y in range(size):
        cy = (y // cell) & 1
        for x in range(size):
            i = y * size + x
            c = c1 if ((x // cell) & 1) ^ cy else c2
            if noise:
                k = 1.0 + grain * (noise[i] - 0.5)
                c = (c[0] * k, c[1] * k, c[2] * k)
            tex.set(i, c)
    return tex


def tex_stripes(size, colors, period_px, rng):
    """Diagonal stripes cycling through colours, tileable (period divides the diagonal)."""
    tex = Tex(size, size)
    noise = fbm(rng, size, size, 4, 4)
    n = len(colors)
    for y in range(size):
        for x in range(size):
            i = y * size + x
            s = (x + y) % size
            band = (s // period_px) % n
            frac = (s % period_px) / period_px
            c = colors[band]
            # a thin dark line at each stripe edge makes the edges high-frequency
            if frac < 0.06:
                c = vmul(c, 0.35)
            k = 0.9 + 0.2 * noise[i]
            tex.set(i, vmul(c, k))
    return tex


def tex_glyphs(size, rng, paper=(0.88, 0.85, 0.76), ink=(0.08, 0.08, 0.12), cell=2,
               margin=16, line_gap=6):
    """Text-like page: words of random 3x5 glyph bitmaps (cell texels per glyph pixel)."""
    tex = Tex(size, size)
    noise = fbm(rng, size, size, 16, 3)
    for i in range(size * size):
        k = 0.94 + 0.1 * noise[i]
        tex.set(i, vmul(paper, k))
    glyphs = []
    for _ in range(40):
        bits = [[1 if rng.random() < 0.55 else 0 for _ in range(3)] for _ in range(5)]
        bits[0][rng.randrange(3)] = 1
        bits[4][rng.randrange(3)] = 1
        glyphs.append(bits)
    gw = 3 * cell + cell  # glyph advance
    gh = 5 * cell
    y = margin
    while y + gh < size - margin:
        x = margin
        while True:
            word = rng.randint(2, 8)
            if x + word * gw >= size - margin:
                break
            for _ in range(word):
                g = glyphs[rng.randrange(len(glyphs))]
                for gy in range(5):
                    for gx in range(3):
                        if g[gy][gx]:
                            for py in range(cell):
                                for px in range(cell):
                                    tex.set((y + gy * cell + py) * size + x + gx * cell + px, ink)
                x += gw
            x += gw  # space
        y += gh + line_gap
    return tex


def tex_marble(size, rng, c1, c2, vein=(0.15, 0.12, 0.1)):
    """Colour noise with marble-like veins (turbulent fBm through a sine)."""
    tex = Tex(size, size)
    n1 = fbm(rng, size, size, 4, 6)
    n2 = fbm(rng, size, size, 8, 4)
    for y in range(size):
        for x in range(size):
            i = y * size + x
            t = n1[i]
            v = abs(math.sin((x / size * 3.0 + t * 6.0) * math.pi))
            c = mix3(c1, c2, smoothstep(0.3, 0.7, n2[i]))
            c = mix3(vein, c, smoothstep(0.0, 0.25, v))
            tex.set(i, c)
    return tex


def tex_mosaic(size, n, rng, palette, grout=(0.2, 0.2, 0.2)):
    """n x n grid of small tiles in random palette colours with thin grout lines."""
    tex = Tex(size, size)
    cell = size // n
    colors = [[palette[rng.randrange(len(palette))] for _ in range(n)] for _ in range(n)]
    shade = [[0.85 + 0.3 * rng.random() for _ in range(n)] for _ in range(n)]
    for y in range(size):
        cy, fy = divmod(y, cell)
        for x in range(size):
            cx, fx = divmod(x, cell)
            i = y * size + x
            if fx < 2 or fy < 2:
                tex.set(i, grout)
            else:
                tex.set(i, vmul(colors[cy][cx], shade[cy][cx]))
    return tex


def tex_bricks(size, rng, courses, bricks_per_course, mortar_px):
    """Running-bond brick wall, tileable; per-brick colour variation plus surface noise."""
    tex = Tex(size, size)
    noise = fbm(rng, size, size, 32, 4)
    grain = [rng.random() for _ in range(size * size)]
    course_h = size // courses
    brick_w = size // bricks_per_course
    palette = [(0.74, 0.40, 0.30), (0.68, 0.36, 0.27), (0.78, 0.48, 0.35), (0.62, 0.34, 0.28),
               (0.72, 0.44, 0.34), (0.58, 0.31, 0.24)]
    brick_col = [[vmul(palette[rng.randrange(len(palette))], 0.9 + 0.2 * rng.random())
                  for _ in range(bricks_per_course)] for _ in range(courses)]
    mortar = (0.78, 0.76, 0.72)
    for y in range(size):
        row, fy = divmod(y, course_h)
        offset = (brick_w // 2) if (row & 1) else 0
        for x in range(size):
            i = y * size + x
            xs = (x + offset) % size
            col, fx = divmod(xs, brick_w)
            if fy < mortar_px or fx < mortar_px:
                c = vmul(mortar, 0.9 + 0.15 * noise[i])
            else:
                c = vmul(brick_col[row][col], 0.8 + 0.3 * noise[i] + 0.08 * (grain[i] - 0.5))
            tex.set(i, c)
    return tex


def tex_tiles(width, height, cols, rows, rng, base, grout, grout_px, variation=0.06,
              noise_amp=0.08, offset_rows=False):
    """Rectangular tiles with grout (subway tiles when offset_rows)."""
    tex = Tex(width, height)
    noise = fbm(rng, width, height, 16, 4)
    tw = width // cols
    th = height // rows
    tint = [[1.0 - variation + 2.0 * variation * rng.random() for _ in range(cols)]
            for _ in range(rows)]
    for y in range(height):
        row, fy = divmod(y, th)
        off = (tw // 2) if (offset_rows and (row & 1)) else 0
        for x in range(width):
            i = y * width + x
            col, fx = divmod((x + off) % width, tw)
            if fx < grout_px or fy < grout_px:
                c = vmul(grout, 0.9 + 0.2 * noise[i])
            else:
                # a slightly darker bevel next to the grout reads as a tile edge
                edge = min(fx - grout_px, fy - grout_px, tw - 1 - fx, th - 1 - fy)
                bevel = 0.9 if edge < 2 else 1.0
                base_c = base[(row * 7 + col * 3) % len(base)] if isinstance(base, list) else base
                c = vmul(base_c, tint[row][col] * bevel * (1.0 - noise_amp / 2 + noise_amp * noise[i]))
            tex.set(i, c)
    return tex


def tex_wood(width, height, rng, light, dark, rings, vertical=True, knots=0):
    """Plank-like wood grain: thin dark growth lines along v (vertical=True, else along u)
    warped by noise, over fine streaks elongated along the grain."""
    tex = Tex(width, height)
    warp = fbm(rng, width, height, 4, 4, aspect_cells_y=2)
    if vertical:
        streak = fbm(rng, width, height, 96, 3, aspect_cells_y=4)
    else:
        streak = fbm(rng, width, height, 4, 3, aspect_cells_y=96)
    knot_list = [(rng.random(), rng.random(), 0.02 + 0.03 * rng.random()) for _ in range(knots)]
    for y in range(height):
        for x in range(width):
            i = y * width + x
            u = (x / width) if vertical else (y / height)
            v = (y / height) if vertical else (x / width)
            phase = u * rings + 1.5 * warp[i]
            for kx, ky, kr in knot_list:
                du = (u - kx + 0.5) % 1.0 - 0.5
                dv = ((v - ky + 0.5) % 1.0 - 0.5) * 0.3
                phase += kr / (math.sqrt(du * du + dv * dv) + kr)
            line = max(0.0, math.cos(2.0 * math.pi * phase)) ** 6
            band = 0.5 + 0.5 * math.cos(2.0 * math.pi * phase + 1.0)
            t = clamp01(0.15 + 0.55 * line + 0.15 * band + 0.45 * (streak[i] - 0.5))
            tex.set(i, mix3(light, dark, t))
    return tex


def tex_noise_color(size, rng, c1, c2, cells=8, octaves=5, grain=0.0, grain_rng=None):
    """Smooth two-colour fBm mottling plus optional per-texel grain (felt, soil, plaster)."""
    tex = Tex(size, size)
    n = fbm(rng, size, size, cells, octaves)
    g = [grain_rng.random() for _ in range(size * size)] if grain > 0.0 else None
    for i in range(size * size):
        c = mix3(c1, c2, n[i])
        if g:
            c = vmul(c, 1.0 + grain * (g[i] - 0.5))
        tex.set(i, c)
    return tex


def tex_leaf(width, height, rng):
    """Leaf blade colours across (u) and along (v, 0 = base, 1 = tip): midrib and side veins."""
    tex = Tex(width, height)
    noise = fbm(rng, width, height, 8, 3)
    base = (0.24, 0.50, 0.14)
    edge = (0.15, 0.36, 0.09)
    vein = (0.52, 0.68, 0.30)
    for y in range(height):
        v = (y + 0.5) / height
        for x in range(width):
            i = y * width + x
            u = (x + 0.5) / width
            a = abs(u - 0.5) * 2.0  # 0 at the midrib, 1 at the edge
            c = mix3(base, edge, a * a)
            c = vmul(c, 0.88 + 0.24 * noise[i])
            mid = max(0.0, 1.0 - abs(u - 0.5) * width / 3.0)
            # side veins run from the midrib toward the tip at about 40 degrees
            s = (v * 7.0 - a * 0.9) % 1.0
            side = max(0.0, 1.0 - abs(s - 0.5) * 14.0) * (1.0 - a) * 0.6
            c = mix3(c, vein, clamp01(max(mid, side)))
            tex.set(i, c)
    return tex


def tex_metal_roughness(size, rng, rough_lo, rough_hi, metallic=0.0, cells=16):
    """glTF metallicRoughness texture: G = roughness, B = metallic (linear, R unused)."""
    tex = Tex(size, size)
    n = fbm(rng, size, size, cells, 4)
    for i in range(size * size):
        tex.set(i, (1.0, rough_lo + (rough_hi - rough_lo) * n[i], metallic))
    return tex


# ----------------------------------------------------------------------------------------------
# Triangle meshes.

class Geo:
    """Indexed triangle mesh with per-vertex position, normal and uv."""

    def __init__(self, name=""):
        self.name = name
        self.p = []
        self.n = []
        self.t = []
        self.idx = []

    def vert(self, p, n, uv):
        self.p.append(p)
        self.n.append(vnorm(n))
        self.t.append(uv)
        return len(self.p) - 1

    def tri(self, a, b, c):
        """Adds a triangle wound counter-clockwise seen from the side its normals point to."""
        pa, pb, pc = self.p[a], self.p[b], self.p[c]
        if pa == pb or pb == pc or pa == pc:
            return  # degenerate (sphere poles)
        gn = vcross(vsub(pb, pa), vsub(pc, pa))
        sn = vadd(vadd(self.n[a], self.n[b]), self.n[c])
        if vdot(gn, sn) < 0.0:
            b, c = c, b
        self.idx.extend((a, b, c))

    def quad(self, a, b, c, d):
        self.tri(a, b, c)
        self.tri(a, c, d)

    def ntris(self):
        return len(self.idx) // 3

    def grid(self, nu, nv, fn):
        """Parametric patch: fn(u, v) -> (p, n, uv) for u, v in [0, 1]."""
        base = len(self.p)
        for j in range(nv + 1):
            for i in range(nu + 1):
                p, n, uv = fn(i / nu, j / nv)
                self.vert(p, n, uv)
        row = nu + 1
        for j in range(nv):
            for i in range(nu):
                a = base + j * row + i
                self.quad(a, a + 1, a + row + 1, a + row)

    def face(self, origin, right, down, uv_scale=(1.0, 1.0), uv_offset=(0.0, 0.0)):
        """Rectangle with uv (0,0) at origin (its top-left seen from the front), u along
        `right` and v along `down`; the front side is right x (-down)."""
        n = vnorm(vcross(right, vmul(down, -1.0)))
        su, sv = uv_scale
        ou, ov = uv_offset
        corners = [(origin, (ou, ov)), (vadd(origin, right), (ou + su, ov)),
                   (vadd(vadd(origin, right), down), (ou + su, ov + sv)),
                   (vadd(origin, down), (ou, ov + sv))]
        ids = [self.vert(p, n, uv) for p, uv in corners]
        self.quad(ids[0], ids[3], ids[2], ids[1])

    def box(self, lo, hi, uv_per_m=None, faces="xXyYzZ"):
        """Axis-aligned box. uv_per_m: None maps each face to [0,1]^2, else world-scaled uv."""
        x0, y0, z0 = lo
        x1, y1, z1 = hi
        dx, dy, dz = x1 - x0, y1 - y0, z1 - z0

        def sc(w, h):
            return (1.0, 1.0) if uv_per_m is None else (w * uv_per_m, h * uv_per_m)

        if "Z" in faces:  # front, +Z
            self.face((x0, y1, z1), (dx, 0, 0), (0, -dy, 0), sc(dx, dy))
        if "z" in faces:  # back, -Z
            self.face((x1, y1, z0), (-dx, 0, 0), (0, -dy, 0), sc(dx, dy))
        if "X" in faces:  # right, +X
            self.face((x1, y1, z1), (0, 0, -dz), (0, -dy, 0), sc(dz, dy))
        if "x" in faces:  # left, -X
            self.face((x0, y1, z0), (0, 0, dz), (0, -dy, 0), sc(dz, dy))
        if "Y" in faces:  # top, +Y
            self.face((x0, y1, z0), (dx, 0, 0), (0, 0, dz), sc(dx, dz))
        if "y" in faces:  # bottom, -Y
            self.face((x0, y0, z1), (dx, 0, 0), (0, 0, -dz), sc(dx, dz))

    def sphere(self, center, radius, nu, nv, uv_scale=(1.0, 1.0)):
        cx, cy, cz = center

        def fn(u, v):
            phi = 2.0 * math.pi * u
            theta = math.pi * v
            n = (math.sin(theta) * math.cos(phi), math.cos(theta), -math.sin(theta) * math.sin(phi))
            if v == 0.0 or v == 1.0:
                n = (0.0, n[1], 0.0)  # exact poles so the degenerate triangles are dropped
            return (cx + radius * n[0], cy + radius * n[1], cz + radius * n[2]), n, \
                   (u * uv_scale[0], v * uv_scale[1])

        self.grid(nu, nv, fn)

    def torus(self, center, major, minor, nu, nv, axis="y"):
        """Torus around the given axis through `center` (axis 'y': lying flat, 'z': upright)."""
        cx, cy, cz = center

        def fn(u, v):
            phi = 2.0 * math.pi * u
            th = 2.0 * math.pi * v
            ring = major + minor * math.cos(th)
            if axis == "y":
                p = (ring * math.cos(phi), minor * math.sin(th), -ring * math.sin(phi))
                n = (math.cos(th) * math.cos(phi), math.sin(th), -math.cos(th) * math.sin(phi))
            else:
                p = (ring * math.cos(phi), ring * math.sin(phi), minor * math.sin(th))
                n = (math.cos(th) * math.cos(phi), math.cos(th) * math.sin(phi), math.sin(th))
            return (cx + p[0], cy + p[1], cz + p[2]), n, (u * 4.0, v)

        self.grid(nu, nv, fn)

    def cylinder(self, center, radius, height, nu, caps=True, uv_scale=(1.0, 1.0)):
        """Vertical cylinder standing on `center` (its bottom centre)."""
        cx, cy, cz = center

        def side(u, v):
            phi = 2.0 * math.pi * u
            n = (math.cos(phi), 0.0, -math.sin(phi))
            return (cx + radius * n[0], cy + height * (1.0 - v), cz + radius * n[2]), n, \
                   (u * uv_scale[0], v * uv_scale[1])

        self.grid(nu, 1, side)
        if caps:
            for y, ny in ((cy + height, 1.0), (cy, -1.0)):
                c = self.vert((cx, y, cz), (0, ny, 0), (0.5, 0.5))
                ring = []
                for i in range(nu + 1):
                    phi = 2.0 * math.pi * i / nu
                    ring.append(self.vert((cx + radius * math.cos(phi), y, cz - radius * math.sin(phi)),
                                          (0, ny, 0), (0.5 + 0.5 * math.cos(phi), 0.5 - 0.5 * math.sin(phi))))
                for i in range(nu):
                    self.tri(c, ring[i], ring[i + 1])

    def lathe(self, profile, nu, center=(0.0, 0.0, 0.0), uv_scale=(1.0, 1.0)):
        """Surface of revolution about +Y of a polyline profile [(radius, y), ...] whose
        outward side is to the right when walking it; normals from the profile tangent."""
        cx, cy, cz = center
        lengths = [0.0]
        for k in range(1, len(profile)):
            lengths.append(lengths[-1] + math.hypot(profile[k][0] - profile[k - 1][0],
                                                    profile[k][1] - profile[k - 1][1]))
        total = lengths[-1]
        base = len(self.p)
        for k, (r, y) in enumerate(profile):
            a = profile[max(k - 1, 0)]
            b = profile[min(k + 1, len(profile) - 1)]
            tr, ty = b[0] - a[0], b[1] - a[1]
            # outward normal in the (r, y) plane: the tangent turned clockwise
            nr, ny = ty, -tr
            ln = math.hypot(nr, ny)
            nr, ny = nr / ln, ny / ln
            for i in range(nu + 1):
                phi = 2.0 * math.pi * i / nu
                c, s = math.cos(phi), -math.sin(phi)
                self.vert((cx + r * c, cy + y, cz + r * s), (nr * c, ny, nr * s),
                          (i / nu * uv_scale[0], lengths[k] / total * uv_scale[1]))
        row = nu + 1
        for k in range(len(profile) - 1):
            for i in range(nu):
                a = base + k * row + i
                self.quad(a, a + 1, a + row + 1, a + row)

    def tube(self, points, radius, sides, closed_ends=False, radius_end=None, up_hint=(0, 0, 1)):
        """Tube of circular section swept along a polyline (rotation-minimising frames)."""
        n = len(points)
        tangents = []
        for k in range(n):
            a = points[max(k - 1, 0)]
            b = points[min(k + 1, n - 1)]
            tangents.append(vnorm(vsub(b, a)))
        ref = vnorm(vcross(tangents[0], up_hint))
        if vlen(ref) < 1e-6:
            ref = vnorm(vcross(tangents[0], (1.0, 0.0, 0.0)))
        frames = []
        for k in range(n):
            t = tangents[k]
            ref = vnorm(vsub(ref, vmul(t, vdot(ref, t))))
            frames.append((ref, vcross(t, ref)))
        length = [0.0]
        for k in range(1, n):
            length.append(length[-1] + vlen(vsub(points[k], points[k - 1])))
        base = len(self.p)
        r_end = radius if radius_end is None else radius_end
        for k in range(n):
            f1, f2 = frames[k]
            rk = radius + (r_end - radius) * (k / (n - 1))
            for i in range(sides + 1):
                a = 2.0 * math.pi * i / sides
                d = vadd(vmul(f1, math.cos(a)), vmul(f2, math.sin(a)))
                self.vert(vadd(points[k], vmul(d, rk)), d, (i / sides, length[k] / max(length[-1], 1e-9)))
        row = sides + 1
        for k in range(n - 1):
            for i in range(sides):
                a = base + k * row + i
                self.quad(a, a + 1, a + row + 1, a + row)
        if closed_ends:
            for k, sign in ((0, -1.0), (n - 1, 1.0)):
                nrm = vmul(tangents[k], sign)
                c = self.vert(points[k], nrm, (0.5, 0.5))
                ring = []
                f1, f2 = frames[k]
                rk = radius if k == 0 else r_end
                for i in range(sides + 1):
                    a = 2.0 * math.pi * i / sides
                    d = vadd(vmul(f1, math.cos(a)), vmul(f2, math.sin(a)))
                    ring.append(self.vert(vadd(points[k], vmul(d, rk)), nrm, (0.5, 0.5)))
                for i in range(sides):
                    self.tri(c, ring[i], ring[i + 1])


def smooth_normals_patch(geo, first_vertex, first_index):
    """Replaces the normals of vertices >= first_vertex by area-weighted face normals of the
    triangles added since first_index (used for the curved leaf blades)."""
    acc = {}
    for k in range(first_index, len(geo.idx), 3):
        a, b, c = geo.idx[k:k + 3]
        fn = vcross(vsub(geo.p[b], geo.p[a]), vsub(geo.p[c], geo.p[a]))
        for v in (a, b, c):
            s = acc.get(v, (0.0, 0.0, 0.0))
            acc[v] = vadd(s, fn)
    for v in range(first_vertex, len(geo.p)):
        if v in acc and vlen(acc[v]) > 0.0:
            geo.n[v] = vnorm(acc[v])


# ----------------------------------------------------------------------------------------------
# glTF writer.

REPEAT, MIRRORED_REPEAT, CLAMP_TO_EDGE = 10497, 33648, 33071
LINEAR = 9729
FLOAT, UNSIGNED_INT = 5126, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


def _f32(values):
    a = array.array("f", values)
    if sys.byteorder != "little":
        a.byteswap()
    return a


class Gltf:
    def __init__(self, name):
        self.name = name
        self.bin = bytearray()
        self.doc = {
            "asset": {"version": "2.0", "generator": GENERATOR},
            "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],
            "scene": 0,
            "scenes": [{"name": name, "nodes": []}],
            "nodes": [], "meshes": [], "materials": [], "textures": [], "images": [],
            "samplers": [], "cameras": [], "accessors": [], "bufferViews": [], "buffers": [],
            "extensions": {"KHR_lights_punctual": {"lights": []}},
        }
        self.files = {}          # file name -> bytes (PNG images)
        self.tex_index = {}      # file name -> texture index
        self.sampler_index = {}
        self.parents = {}
        self.mesh_tris = []      # triangles per glTF mesh
        self.camera_info = None
        self.notes = []          # human-readable facts for the summary

    # -- buffers
    def _view(self, data, target):
        while len(self.bin) % 4:
            self.bin.append(0)
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data), "target": target}
        self.bin += data
        self.doc["bufferViews"].append(view)
        return len(self.doc["bufferViews"]) - 1

    def _accessor(self, values_f32, comp_count, type_name, with_minmax=False):
        data = values_f32.tobytes()
        view = self._view(data, ARRAY_BUFFER)
        acc = {"bufferView": view, "componentType": FLOAT, "count": len(values_f32) // comp_count,
               "type": type_name}
        if with_minmax:
            vals = list(values_f32) if sys.byteorder == "little" else list(_f32(values_f32))
            acc["min"] = [min(vals[c::comp_count]) for c in range(comp_count)]
            acc["max"] = [max(vals[c::comp_count]) for c in range(comp_count)]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def geometry(self, geo):
        """Uploads a Geo; the returned handle can be shared by several meshes/primitives."""
        assert geo.idx, geo.name
        pos = _f32([c for p in geo.p for c in p])
        nrm = _f32([c for n in geo.n for c in n])
        uvs = _f32([c for t in geo.t for c in t])
        ind = array.array("I", geo.idx)
        if sys.byteorder != "little":
            ind.byteswap()
        attrs = {"POSITION": self._accessor(pos, 3, "VEC3", True),
                 "NORMAL": self._accessor(nrm, 3, "VEC3"),
                 "TEXCOORD_0": self._accessor(uvs, 2, "VEC2")}
        view = self._view(ind.tobytes(), ELEMENT_ARRAY_BUFFER)
        self.doc["accessors"].append({"bufferView": view, "componentType": UNSIGNED_INT,
                                      "count": len(geo.idx), "type": "SCALAR"})
        return {"attributes": attrs, "indices": len(self.doc["accessors"]) - 1, "tris": geo.ntris()}

    def mesh(self, name, prims):
        """prims: [(geometry handle or Geo, material index)]."""
        out = []
        tris = 0
        for g, mat in prims:
            if isinstance(g, Geo):
                g = self.geometry(g)
            out.append({"attributes": dict(g["attributes"]), "indices": g["indices"],
                        "material": mat, "mode": 4})
            tris += g["tris"]
        self.doc["meshes"].append({"name": name, "primitives": out})
        self.mesh_tris.append(tris)
        return len(self.doc["meshes"]) - 1

    # -- materials and textures
    def sampler(self, wrap):
        if wrap not in self.sampler_index:
            self.doc["samplers"].append({"magFilter": LINEAR, "minFilter": LINEAR,
                                         "wrapS": wrap, "wrapT": wrap})
            self.sampler_index[wrap] = len(self.doc["samplers"]) - 1
        return self.sampler_index[wrap]

    def texture(self, file_name, make_tex, wrap=REPEAT):
        """make_tex: callable returning a Tex (only called once per file name)."""
        if file_name not in self.tex_index:
            tex = make_tex()
            assert tex.w <= 1024 and tex.h <= 1024
            self.files[file_name] = tex.png()
            self.doc["images"].append({"name": file_name[:-4], "uri": file_name, "mimeType": "image/png"})
            self.doc["textures"].append({"sampler": self.sampler(wrap), "source": len(self.doc["images"]) - 1})
            self.tex_index[file_name] = len(self.doc["textures"]) - 1
        return self.tex_index[file_name]

    def material(self, name, base=(0.8, 0.8, 0.8), base_tex=None, metallic=0.0, roughness=0.5,
                 mr_tex=None, emissive=None, emissive_strength=None, double_sided=False):
        pbr = {"baseColorFactor": [r6(base[0]), r6(base[1]), r6(base[2]), 1.0]}
        if base_tex is not None:
            pbr["baseColorTexture"] = {"index": base_tex}
        pbr["metallicFactor"] = r6(metallic)
        pbr["roughnessFactor"] = r6(roughness)
        if mr_tex is not None:
            pbr["metallicRoughnessTexture"] = {"index": mr_tex}
        m = {"name": name, "pbrMetallicRoughness": pbr}
        if emissive is not None:
            m["emissiveFactor"] = [r6(c) for c in emissive]
            if emissive_strength is not None:
                m["extensions"] = {"KHR_materials_emissive_strength":
                                   {"emissiveStrength": r6(emissive_strength)}}
        if double_sided:
            m["doubleSided"] = True
        self.doc["materials"].append(m)
        return len(self.doc["materials"]) - 1

    def area_light_material(self, name, color, radiance):
        """Emitter of the given radiance (W/(m^2 sr) per channel at colour (1,1,1)):
        emissiveFactor = colour scaled to max 1, strength = radiance * max(colour)."""
        peak = max(color)
        factor = [c / peak for c in color]
        return self.material(name, base=(0.9, 0.9, 0.9), roughness=1.0, emissive=factor,
                             emissive_strength=radiance * peak)

    # -- nodes
    def node(self, name, mesh=None, t=None, r=None, s=None, parent=None, **extra):
        n = {"name": name}
        if t is not None and any(abs(c) > 0.0 for c in t):
            n["translation"] = [r6(c) for c in t]
        if r is not None:
            n["rotation"] = list(r)
        if s is not None:
            n["scale"] = [r6(c) for c in s]
        if mesh is not None:
            n["mesh"] = mesh
        n.update(extra)
        self.doc["nodes"].append(n)
        idx = len(self.doc["nodes"]) - 1
        if parent is None:
            self.doc["scenes"][0]["nodes"].append(idx)
        else:
            self.doc["nodes"][parent].setdefault("children", []).append(idx)
            self.parents[idx] = parent
        return idx

    def light(self, name, kind, color, intensity, t, direction=None, inner=None, outer=None):
        """kind: point | spot | directional. Spots and directional lights shine along -Z of
        their node, so `direction` sets the node rotation."""
        lt = {"name": name, "type": kind, "color": [r6(c) for c in color], "intensity": r6(intensity)}
        if kind == "spot":
            lt["spot"] = {"innerConeAngle": r6(inner), "outerConeAngle": r6(outer)}
        lights = self.doc["extensions"]["KHR_lights_punctual"]["lights"]
        lights.append(lt)
        rot = quat_look(direction) if direction is not None else None
        return self.node(name, t=t, r=rot, extensions={"KHR_lights_punctual": {"light": len(lights) - 1}})

    def camera(self, name, eye, target, yfov_deg, focus_point, fstop):
        """Perspective camera at eye looking at target; focus_distance is the depth of
        focus_point along the view axis."""
        right, up, back = look_at_basis(eye, target)
        forward = vmul(back, -1.0)
        focus = vdot(vsub(focus_point, eye), forward)
        yfov = math.radians(yfov_deg)
        cam = {"name": name, "type": "perspective",
               "perspective": {"yfov": r6(yfov), "aspectRatio": ASPECT, "znear": 0.05, "zfar": 100.0},
               "extras": {"fdof": {"focus_distance": r6(round(focus, 3)), "fstop": fstop}}}
        self.doc["cameras"].append(cam)
        self.node(name, t=eye, r=quat_from_basis(right, up, back), camera=len(self.doc["cameras"]) - 1)
        self.camera_info = {"eye": eye, "forward": forward, "yfov": r6(yfov), "focus": r6(round(focus, 3)),
                            "fstop": fstop}

    # -- output
    def write(self, folder):
        os.makedirs(folder, exist_ok=True)
        while len(self.bin) % 4:
            self.bin.append(0)
        bin_name = self.name + ".bin"
        self.doc["buffers"] = [{"uri": bin_name, "byteLength": len(self.bin)}]
        for key in ("textures", "images", "samplers"):
            if not self.doc[key]:
                del self.doc[key]
        text = json.dumps(self.doc, indent=1, ensure_ascii=True) + "\n"
        written = {self.name + ".gltf": text.encode("ascii"), bin_name: bytes(self.bin)}
        written.update(self.files)
        for file_name in sorted(written):
            with open(os.path.join(folder, file_name), "wb") as f:
                f.write(written[file_name])
        return sorted(written)


def coc_px(z, z_focus, yfov, fstop, height_px=DESIGN_HEIGHT_PX):
    """Circle-of-confusion diameter in pixels (docs/scenes.md): F = 12 mm / tan(yfov/2),
    A = F / N, c = A |z - z_f| / (z z_f) * H / (2 tan(yfov/2))."""
    th = math.tan(yfov / 2.0)
    aperture = SENSOR_HALF_HEIGHT_M / th / fstop
    return aperture * abs(z - z_focus) / (z * z_focus) * height_px / (2.0 * th)


def fstop_for_blur(z_ref, z_focus, yfov_deg, target_px):
    """f-number (one decimal) giving target_px of blur at depth z_ref."""
    n = coc_px(z_ref, z_focus, math.radians(yfov_deg), 1.0) / target_px
    return round(n, 1)


# ----------------------------------------------------------------------------------------------
# Scene 1: cubes. Six textured cubes from ~1 m to ~6 m on a tiled floor before a brick wall
# at 8 m, one emissive area light and one point light.

def unit_cube_geo(name):
    geo = Geo(name)
    geo.box((-0.5, -0.5, -0.5), (0.5, 0.5, 0.5))
    return geo


def emissive_quad_geo(name, width_m, height_m):
    """Quad in the local XY plane facing local -Z (so it can be aimed like a spot)."""
    geo = Geo(name)
    geo.face((width_m / 2, height_m / 2, 0.0), (-width_m, 0, 0), (0, -height_m, 0))
    return geo


AREA_CUBES = 24.0
POINT_CUBES = 55.0


def build_cubes():
    g = Gltf("cubes")

    floor_tex = g.texture("floor_tiles.png", lambda: tex_tiles(
        512, 512, 2, 2, random.Random(11), [(0.62, 0.58, 0.52), (0.52, 0.50, 0.47)],
        (0.30, 0.29, 0.27), 5, variation=0.08, noise_amp=0.25))
    wall_tex = g.texture("wall_bricks.png", lambda: tex_bricks(1024, random.Random(12), 16, 5, 6),
                         wrap=MIRRORED_REPEAT)
    textures = [
        ("text", g.texture("cube_text.png", lambda: tex_glyphs(512, random.Random(13)))),
        ("checker_coarse", g.texture("cube_checker4.png", lambda: tex_checker(
            512, 4, (0.85, 0.15, 0.12), (0.92, 0.90, 0.85), random.Random(14), 0.08))),
        ("stripes", g.texture("cube_stripes.png", lambda: tex_stripes(
            512, [(0.95, 0.75, 0.15), (0.15, 0.35, 0.75), (0.9, 0.9, 0.88)], 32, random.Random(15)))),
        ("marble", g.texture("cube_marble.png", lambda: tex_marble(
            512, random.Random(16), (0.75, 0.72, 0.68), (0.55, 0.62, 0.70)))),
        ("checker_fine", g.texture("cube_checker16.png", lambda: tex_checker(
            512, 16, (0.10, 0.45, 0.20), (0.90, 0.88, 0.80), random.Random(17), 0.06))),
        ("mosaic", g.texture("cube_mosaic.png", lambda: tex_mosaic(
            512, 16, random.Random(18), [(0.85, 0.30, 0.20), (0.95, 0.80, 0.25), (0.25, 0.55, 0.80),
                                         (0.30, 0.70, 0.40), (0.90, 0.88, 0.84)]))),
    ]
    floor_mat = g.material("floor", base_tex=floor_tex, roughness=0.6)
    wall_mat = g.material("wall_brick", base_tex=wall_tex, roughness=0.9)

    floor = Geo("floor")
    floor.face((-6.0, 0.0, -8.0), (12.0, 0, 0), (0, 0, 9.5), (12.0, 9.5))
    g.node("floor", g.mesh("floor", [(floor, floor_mat)]))
    wall = Geo("wall")
    wall.face((-6.0, 5.0, -8.0), (12.0, 0, 0), (0, -5.0, 0), (12.0 / 1.2, 5.0 / 1.2))
    g.node("wall", g.mesh("wall", [(wall, wall_mat)]))

    cube = g.geometry(unit_cube_geo("cube"))
    # (texture, edge m, x, z, yaw deg, lift above floor m); the camera is at z = 0.
    layout = [("text", 0.18, -0.20, -1.00, 28.0, 0.30),
              ("checker_coarse", 0.32, 0.30, -1.85, -22.0, 0.0),
              ("stripes", 0.40, -0.42, -2.90, 40.0, 0.20),
              ("marble", 0.48, 0.45, -3.80, 12.0, 0.0),
              ("checker_fine", 0.56, -1.05, -4.90, -30.0, 0.30),
              ("mosaic", 0.75, 1.25, -6.20, 18.0, 0.0)]
    group = g.node("cubes")
    centres = []
    for k, (tname, edge, x, z, yaw, lift) in enumerate(layout):
        tex = dict(textures)[tname]
        mat = g.material("cube_" + tname, base_tex=tex, roughness=0.45)
        mesh = g.mesh("cube_" + tname, [(cube, mat)])
        centre = (x, lift + edge / 2, z)
        g.node("cube%d_%s" % (k + 1, tname), mesh, t=centre, r=quat_axis_angle((0, 1, 0), math.radians(yaw)),
               s=(edge, edge, edge), parent=group)
        centres.append(centre)

    # Area light: a 1 m square panel above and behind the camera, aimed into the scene.
    panel = g.area_light_material("area_light", (1.0, 0.97, 0.92), AREA_CUBES)
    quad = g.mesh("area_light", [(emissive_quad_geo("area_light", 1.0, 1.0), panel)])
    g.node("area_light", quad, t=(0.5, 2.8, 0.3), r=quat_look((-0.5, -2.3, -3.3)))
    g.light("point_light", "point", (1.0, 0.90, 0.76), POINT_CUBES, t=(-0.5, 3.2, -5.6))

    eye = (0.0, 0.62, 0.0)
    target = (0.05, 0.25, -3.5)
    yfov = 30.0
    fwd = vnorm(vsub(target, eye))
    depth = [vdot(vsub(c, eye), fwd) for c in centres]
    fstop = fstop_for_blur(depth[0], depth[2], yfov, 22.0)
    g.camera("camera", eye, target, yfov, centres[2], fstop)
    return g




# ----------------------------------------------------------------------------------------------
# Scene 2: snooker. A full-size table (3.57 x 1.78 m bed) seen from a low camera at one end,
# fourteen glossy balls spread from 0.6 m to 3.6 m, a long rectangular lamp above the table.

LAMP_SNOOKER = 13.0
FILL_SNOOKER = 3.0
BALL_RADIUS = 0.02625
BED_HALF_X = 0.889
BED_HALF_Z = 1.778


def prism(geo, profile, start, end, up=(0.0, 1.0, 0.0)):
    """Extrudes a convex profile [(s, h)] along the segment start->end, s measured along
    `outward` = direction x up (so walk the sides with the table on your left) and h along
    up; flat-shaded sides, closed ends."""
    axis = vnorm(vsub(end, start))
    outward = vnorm(vcross(axis, up))
    length = vlen(vsub(end, start))

    def at(base, sh):
        return vadd(base, vadd(vmul(outward, sh[0]), vmul(up, sh[1])))

    n = len(profile)
    centre = (sum(p[0] for p in profile) / n, sum(p[1] for p in profile) / n)
    for k in range(n):
        a, b = profile[k], profile[(k + 1) % n]
        mid = ((a[0] + b[0]) / 2 - centre[0], (a[1] + b[1]) / 2 - centre[1])
        edge = (b[0] - a[0], b[1] - a[1])
        nrm2 = (edge[1], -edge[0])
        if nrm2[0] * mid[0] + nrm2[1] * mid[1] < 0.0:
            nrm2 = (-nrm2[0], -nrm2[1])
        nrm = vnorm(vadd(vmul(outward, nrm2[0]), vmul(up, nrm2[1])))
        elen = math.hypot(edge[0], edge[1])
        ids = [geo.vert(at(start, a), nrm, (0.0, 0.0)), geo.vert(at(end, a), nrm, (length * 2.0, 0.0)),
               geo.vert(at(end, b), nrm, (length * 2.0, elen * 2.0)), geo.vert(at(start, b), nrm, (0.0, elen * 2.0))]
        geo.quad(*ids)
    for base, nrm in ((start, vmul(axis, -1.0)), (end, axis)):
        ids = [geo.vert(at(base, sh), nrm, (sh[0] * 2.0, sh[1] * 2.0)) for sh in profile]
        for k in range(1, n - 1):
            geo.tri(ids[0], ids[k], ids[k + 1])


def tex_carpet(size, rng):
    """Dark red carpet with a repeating gold diamond lattice and pile noise."""
    tex = Tex(size, size)
    noise = fbm(rng, size, size, 32, 3)
    grain = [rng.random() for _ in range(size * size)]
    for y in range(size):
        for x in range(size):
            i = y * size + x
            u = (x / size * 4.0) % 1.0
            v = (y / size * 4.0) % 1.0
            d = abs(u - 0.5) + abs(v - 0.5)
            c = (0.42, 0.08, 0.07)
            if abs(d - 0.42) < 0.035:
                c = (0.62, 0.48, 0.20)
            elif d < 0.12:
                c = (0.20, 0.10, 0.08)
            tex.set(i, vmul(c, 0.8 + 0.25 * noise[i] + 0.15 * (grain[i] - 0.5)))
    return tex


def tex_wallpaper(size, rng):
    """Muted green stripes with a fine damask-like noise band."""
    tex = Tex(size, size)
    noise = fbm(rng, size, size, 16, 4)
    for y in range(size):
        for x in range(size):
            i = y * size + x
            band = (x * 8 // size) & 1
            c = (0.36, 0.42, 0.34) if band else (0.30, 0.35, 0.29)
            if (x * 32 // size) % 4 == 0 and (x * 64 // size) % 2 == 0:
                c = (0.55, 0.50, 0.36)
            tex.set(i, vmul(c, 0.88 + 0.24 * noise[i]))
    return tex


def build_snooker():
    g = Gltf("snooker")
    felt_tex = g.texture("felt.png", lambda: tex_noise_color(
        512, random.Random(21), (0.09, 0.40, 0.13), (0.12, 0.46, 0.16), cells=8, octaves=4,
        grain=0.22, grain_rng=random.Random(22)))
    wood_tex = g.texture("mahogany.png", lambda: tex_wood(
        512, 512, random.Random(23), (0.55, 0.25, 0.13), (0.28, 0.10, 0.05), 9, vertical=False, knots=2),
        wrap=MIRRORED_REPEAT)
    carpet_tex = g.texture("carpet.png", lambda: tex_carpet(256, random.Random(24)))
    wall_tex = g.texture("wallpaper.png", lambda: tex_wallpaper(256, random.Random(25)))

    felt = g.material("felt", base_tex=felt_tex, roughness=0.9)
    wood = g.material("mahogany_varnished", base_tex=wood_tex, roughness=0.3)
    pocket = g.material("pocket_black", base=(0.01, 0.01, 0.01), roughness=0.9)
    carpet = g.material("carpet", base_tex=carpet_tex, roughness=1.0)
    wallpaper = g.material("wallpaper", base_tex=wall_tex, roughness=0.85)
    metal_dark = g.material("lamp_housing", base=(0.05, 0.12, 0.07), metallic=0.6, roughness=0.4)
    brass = g.material("brass", base=(0.85, 0.65, 0.35), metallic=1.0, roughness=0.2)

    # Room: carpet floor, three walls.
    room = Geo("room_floor")
    room.face((-2.8, 0.0, -3.6), (5.6, 0, 0), (0, 0, 8.0), (5.6 / 1.0, 8.0 / 1.0))
    g.node("floor", g.mesh("floor", [(room, carpet)]))
    walls = Geo("walls")
    walls.face((-2.8, 3.0, -3.6), (5.6, 0, 0), (0, -3.0, 0), (5.6 / 0.8, 3.0 / 0.8))
    walls.face((-2.8, 3.0, 4.4), (0, 0, -8.0), (0, -3.0, 0), (8.0 / 0.8, 3.0 / 0.8))
    walls.face((2.8, 3.0, -3.6), (0, 0, 8.0), (0, -3.0, 0), (8.0 / 0.8, 3.0 / 0.8))
    g.node("walls", g.mesh("walls", [(walls, wallpaper)]))

    # Table, in a node whose origin is the centre of the bed surface (nested transforms).
    bed_y = 0.85
    table = g.node("table", t=(0.0, bed_y, 0.0))
    hx, hz = BED_HALF_X, BED_HALF_Z
    cush_w = 0.05
    rail_w = 0.14
    bed = Geo("bed")
    bed.face((-hx - cush_w, 0.0, -hz - cush_w), (2 * (hx + cush_w), 0, 0), (0, 0, 2 * (hz + cush_w)),
             (2 * (hx + cush_w) / 0.5, 2 * (hz + cush_w) / 0.5))
    # Cushions: felt-covered rubber, nose 36 mm above the bed, in segments between the pockets.
    cushion = Geo("cushions")
    profile = [(0.0, 0.036), (0.012, 0.0), (cush_w, 0.0), (cush_w, 0.045), (0.008, 0.045)]
    gap_corner = 0.085
    gap_middle = 0.06
    for sx in (-1.0, 1.0):
        for z0, z1 in ((-hz + gap_corner, -gap_middle), (gap_middle, hz - gap_corner)):
            if sx > 0:
                cushion_start, cushion_end = (hx, 0.0, z1), (hx, 0.0, z0)
            else:
                cushion_start, cushion_end = (-hx, 0.0, z0), (-hx, 0.0, z1)
            prism(cushion, profile, cushion_start, cushion_end)
    for sz in (-1.0, 1.0):
        x0, x1 = -hx + gap_corner, hx - gap_corner
        if sz > 0:
            prism(cushion, profile, (x0, 0.0, hz), (x1, 0.0, hz))
        else:
            prism(cushion, profile, (x1, 0.0, -hz), (x0, 0.0, -hz))
    # Pockets: black cups at the four corners and the middle of the long sides.
    pockets = Geo("pockets")
    for px, pz in ((-hx, -hz), (hx, -hz), (-hx, 0.0), (hx, 0.0), (-hx, hz), (hx, hz)):
        # centres pushed 25 mm outward (and along z at the corners) so the cup sits under the rail edge
        cx = px + math.copysign(0.025, px)
        cz = pz + (math.copysign(0.025, pz) if pz != 0.0 else 0.0)
        pockets.cylinder((cx, -0.10, cz), 0.055, 0.1012, 32, caps=True)
    # Rails: varnished wood boxes around the cushions, and the body below.
    rails = Geo("rails")
    ro = cush_w + rail_w
    rails.box((hx + cush_w, -0.12, -hz - ro), (hx + ro, 0.05, hz + ro), uv_per_m=1.2)
    rails.box((-hx - ro, -0.12, -hz - ro), (-hx - cush_w, 0.05, hz + ro), uv_per_m=1.2)
    rails.box((-hx - cush_w, -0.12, hz + cush_w), (hx + cush_w, 0.05, hz + ro), uv_per_m=1.2)
    rails.box((-hx - cush_w, -0.12, -hz - ro), (hx + cush_w, 0.05, -hz - cush_w), uv_per_m=1.2)
    rails.box((-hx - 0.06, -0.40, -hz - 0.06), (hx + 0.06, -0.12, hz + 0.06), uv_per_m=1.2)
    for lx in (-hx + 0.05, hx - 0.05):
        for lz in (-hz + 0.05, 0.0, hz - 0.05):
            rails.box((lx - 0.07, -bed_y, lz - 0.07), (lx + 0.07, -0.40, lz + 0.07), uv_per_m=1.2)
    # Brass spots on the rail tops (the sighting diamonds), small discs.
    spots = Geo("rail_spots")
    for k in range(1, 7):
        z = -hz + k * (2 * hz) / 7.0
        for x in (hx + cush_w + rail_w / 2, -hx - cush_w - rail_w / 2):
            spots.cylinder((x, 0.05, z), 0.008, 0.0015, 16)
    for k in range(1, 4):
        x = -hx + k * (2 * hx) / 4.0
        for z in (hz + cush_w + rail_w / 2, -hz - cush_w - rail_w / 2):
            spots.cylinder((x, 0.05, z), 0.008, 0.0015, 16)
    g.node("bed", g.mesh("bed", [(bed, felt)]), parent=table)
    g.node("cushions", g.mesh("cushions", [(cushion, felt)]), parent=table)
    g.node("pockets", g.mesh("pockets", [(pockets, pocket)]), parent=table)
    g.node("rails", g.mesh("rails", [(rails, wood)]), parent=table)
    g.node("rail_spots", g.mesh("rail_spots", [(spots, brass)]), parent=table)

    # Balls: one UV sphere (64 x 32) shared by every ball mesh; glossy dielectric.
    ball = g.geometry(_sphere_geo("ball", BALL_RADIUS, 64, 32))
    colours = {"white": (0.78, 0.76, 0.70), "red": (0.60, 0.025, 0.02), "yellow": (0.85, 0.62, 0.03),
               "green": (0.02, 0.28, 0.07), "brown": (0.28, 0.10, 0.03), "blue": (0.02, 0.08, 0.50),
               "pink": (0.85, 0.32, 0.42), "black": (0.015, 0.015, 0.015)}
    ball_mesh = {}
    for name, col in colours.items():
        mat = g.material("ball_" + name, base=col, roughness=0.08)
        ball_mesh[name] = g.mesh("ball_" + name, [(ball, mat)])
    layout = [("white", 0.10, 1.52), ("red", -0.24, 1.26), ("yellow", 0.36, 0.98), ("red", 0.02, 0.62),
              ("green", -0.55, 0.30), ("brown", 0.26, 0.18), ("blue", -0.08, -0.05), ("red", 0.55, -0.35),
              ("red", -0.30, -0.62), ("pink", 0.12, -0.85), ("red", 0.36, -1.15), ("red", -0.46, -1.30),
              ("black", 0.02, -1.50), ("red", 0.62, -1.62)]
    counts = {}
    positions = {}
    for colour, x, z in layout:
        counts[colour] = counts.get(colour, 0) + 1
        name = "ball_%s%d" % (colour, counts[colour]) if colour == "red" else "ball_" + colour
        g.node(name, ball_mesh[colour], t=(x, BALL_RADIUS, z), parent=table)
        positions[name] = (x, bed_y + BALL_RADIUS, z)

    # Lamp: a long dark housing 1 m above the bed with an emissive panel under it.
    lamp_y = bed_y + 1.0
    housing = Geo("lamp_housing")
    housing.box((-0.32, lamp_y + 0.004, -1.25), (0.32, lamp_y + 0.16, 1.25))
    g.node("lamp_housing", g.mesh("lamp_housing", [(housing, metal_dark)]))
    panel = g.area_light_material("lamp_panel", (1.0, 0.96, 0.88), LAMP_SNOOKER)
    panel_geo = emissive_quad_geo("lamp_panel", 0.5, 2.3)
    g.node("lamp_panel", g.mesh("lamp_panel", [(panel_geo, panel)]), t=(0.0, lamp_y, 0.0),
           r=quat_look((0.0, -1.0, 0.0), up=(0.0, 0.0, -1.0)))
    g.light("fill_light", "point", (0.85, 0.9, 1.0), FILL_SNOOKER, t=(0.4, 2.4, 3.4))

    eye = (0.05, bed_y + 0.20, 2.05)
    target = (0.0, bed_y - 0.06, 0.2)
    yfov = 32.0
    fwd = vnorm(vsub(target, eye))
    near = vdot(vsub(positions["ball_white"], eye), fwd)
    focus_ball = positions["ball_blue"]
    fstop = fstop_for_blur(near, vdot(vsub(focus_ball, eye), fwd), yfov, 22.0)
    g.camera("camera", eye, target, yfov, focus_ball, fstop)
    return g



# ----------------------------------------------------------------------------------------------
# Scene 3: kitchen. A row of oak cabinets with polished curved metal handles, granite
# counter and tiled backsplash at 2.4-3 m, a potted plant with ~1500 small leaves at 0.6-0.9 m
# in the foreground. The handle meshes are instanced under their door nodes.

STRIP_KITCHEN = 30.0
PANEL_KITCHEN = 30.0
POINT_KITCHEN = 6.0
SPOT_KITCHEN = 5.0
WALL_Z = -3.0


def bow_handle_geo(name, radius_arc=0.075, half_angle_deg=62.0, tube=0.006, along=192, around=32):
    """Circular-arc handle in the local XZ plane, feet on the door (z = 0) and bulging to +Z;
    the arc runs 5 degrees past the feet so they are buried in the door."""
    geo = Geo(name)
    a = math.radians(half_angle_deg + 5.0)
    z0 = radius_arc * math.cos(math.radians(half_angle_deg))
    pts = []
    for k in range(along + 1):
        th = -a + 2.0 * a * k / along
        pts.append((radius_arc * math.sin(th), 0.0, radius_arc * math.cos(th) - z0))
    geo.tube(pts, tube, around, up_hint=(0.0, 1.0, 0.0))
    return geo


def d_handle_geo(name, half_span=0.075, reach=0.036, bend=0.014, tube=0.006, bend_steps=48, around=32):
    """Bent-bar 'D' handle in the local YZ plane: two posts out of the door joined by a bar,
    with tight bends (radius `bend`), feet buried 5 mm in the door."""
    geo = Geo(name)
    pts = []

    def straight(p0, p1, steps):
        for k in range(steps):
            pts.append(vlerp(p0, p1, k / steps))

    def arc(centre, start_deg, end_deg, steps):
        for k in range(steps):
            th = math.radians(start_deg + (end_deg - start_deg) * k / steps)
            pts.append((0.0, centre[1] + bend * math.cos(th), centre[2] + bend * math.sin(th)))

    y0, y1 = -half_span, half_span
    straight((0.0, y0, -0.005), (0.0, y0, reach - bend), 4)
    arc((0.0, y0 + bend, reach - bend), 180.0, 90.0, bend_steps)
    straight((0.0, y0 + bend, reach), (0.0, y1 - bend, reach), 12)
    arc((0.0, y1 - bend, reach - bend), 90.0, 0.0, bend_steps)
    straight((0.0, y1, reach - bend), (0.0, y1, -0.005), 4)
    pts.append((0.0, y1, -0.005))
    geo.tube(pts, tube, around, up_hint=(1.0, 0.0, 0.0))
    return geo


def add_leaf(geo, base, direction, normal_hint, length, width, fold, droop):
    """One small leaf blade: 5 rows x 3 columns, V-folded along the midrib and drooping toward
    the tip; uv u across the blade, v from base (0) to tip (1)."""
    t = vnorm(direction)
    side = vnorm(vcross(normal_hint, t))
    nrm = vcross(t, side)
    first_v = len(geo.p)
    first_i = len(geo.idx)
    rows, cols = 5, 3
    for j in range(rows):
        u = j / (rows - 1)
        half_w = 0.5 * width * math.sin(math.pi * (u ** 0.75))
        if j == rows - 1:
            half_w = 0.0
        for i in range(cols):
            v = -1.0 + 2.0 * i / (cols - 1)
            off = vadd(vmul(t, u * length), vmul(side, v * half_w))
            off = vadd(off, vmul(nrm, fold * abs(v) * half_w - droop * u * u * length))
            geo.vert(vadd(base, off), nrm, ((v + 1.0) * 0.5, u))
    for j in range(rows - 1):
        for i in range(cols - 1):
            a = first_v + j * cols + i
            geo.quad(a, a + 1, a + cols + 1, a + cols)
    smooth_normals_patch(geo, first_v, first_i)


def plant_geometry(rng, soil_y):
    """Stems, twigs and leaves of a small-leaved shrub around the local Y axis."""
    stems = Geo("plant_stems")
    leaves = [Geo("plant_leaves_%d" % k) for k in range(3)]
    up = (0.0, 1.0, 0.0)
    n_stems = 26
    n_leaves = 0
    for s_i in range(n_stems):
        az = 2.0 * math.pi * (s_i + rng.random() * 0.7) / n_stems
        tilt = math.radians(5.0 + 32.0 * rng.random())
        out = (math.cos(az), 0.0, -math.sin(az))
        d = vnorm(vadd(vmul(up, math.cos(tilt)), vmul(out, math.sin(tilt))))
        r0 = 0.045 * math.sqrt(rng.random())
        base = (r0 * math.cos(az + 0.5), soil_y, -r0 * math.sin(az + 0.5))
        length = 0.22 + 0.18 * rng.random()
        # quadratic Bezier that arches outward and droops at the tip
        p1 = vadd(base, vmul(d, length * 0.6))
        p2 = vadd(vadd(base, vmul(d, length)), vadd(vmul(out, 0.06), vmul(up, -0.05 * math.sin(tilt))))

        def stem_at(t, base=base, p1=p1, p2=p2):
            a = vlerp(base, p1, t)
            b = vlerp(p1, p2, t)
            return vlerp(a, b, t)

        pts = [stem_at(k / 10.0) for k in range(11)]
        stems.tube(pts, 0.0032, 6, closed_ends=True, radius_end=0.0015)
        n_twigs = 8
        for k in range(n_twigs):
            t = 0.35 + 0.6 * (k + rng.random() * 0.5) / n_twigs
            p = stem_at(t)
            tan = vnorm(vsub(stem_at(min(t + 0.02, 1.0)), stem_at(max(t - 0.02, 0.0))))
            side_az = az + (1.0 if k % 2 else -1.0) * (0.9 + 0.6 * rng.random())
            side = (math.cos(side_az), 0.25 + 0.3 * rng.random(), -math.sin(side_az))
            tw_dir = vnorm(vadd(vmul(tan, 0.6), vmul(vnorm(side), 0.8)))
            tw_len = 0.04 + 0.045 * rng.random()
            tw_pts = [vadd(p, vmul(tw_dir, tw_len * q / 3.0)) for q in range(4)]
            stems.tube(tw_pts, 0.0013, 4, closed_ends=True, radius_end=0.0008)
            for q in range(9):
                lt = 0.12 + 0.88 * q / 8.0
                lp = vadd(p, vmul(tw_dir, tw_len * lt))
                lside = vnorm(vcross(tw_dir, up))
                if vlen(lside) < 1e-6:
                    lside = (1.0, 0.0, 0.0)
                sgn = 1.0 if q % 2 else -1.0
                ldir = vnorm(vadd(vadd(vmul(tw_dir, 0.55), vmul(lside, 0.8 * sgn)),
                                  vmul(up, 0.15 + 0.3 * rng.random())))
                lnorm = vnorm(vadd(up, vmul(vnorm(side), 0.4 * rng.random())))
                ll = 0.024 + 0.02 * rng.random()
                add_leaf(leaves[rng.randrange(3)], lp, ldir, lnorm, ll, ll * (0.42 + 0.12 * rng.random()),
                         0.25 + 0.3 * rng.random(), 0.05 + 0.25 * rng.random())
                n_leaves += 1
        for q in range(10):
            t = 0.45 + 0.55 * q / 9.0
            p = stem_at(t)
            tan = vnorm(vsub(stem_at(min(t + 0.02, 1.0)), stem_at(max(t - 0.02, 0.0))))
            la = rng.random() * 2.0 * math.pi
            radial = (math.cos(la), 0.0, -math.sin(la))
            ldir = vnorm(vadd(vmul(tan, 0.6), vmul(radial, 0.8)))
            lnorm = vnorm(vadd(up, vmul(radial, 0.3)))
            ll = 0.026 + 0.02 * rng.random()
            add_leaf(leaves[rng.randrange(3)], p, ldir, lnorm, ll, ll * 0.5, 0.3, 0.1 + 0.2 * rng.random())
            n_leaves += 1
    return stems, leaves, n_leaves


def build_kitchen():
    g = Gltf("kitchen")
    oak_tex = g.texture("oak.png", lambda: tex_wood(
        512, 512, random.Random(31), (0.80, 0.62, 0.42), (0.50, 0.32, 0.17), 22, vertical=True, knots=1),
        wrap=MIRRORED_REPEAT)
    block_tex = g.texture("butcher_block.png", lambda: tex_wood(
        512, 512, random.Random(32), (0.80, 0.62, 0.42), (0.50, 0.32, 0.18), 24, vertical=False))
    granite_tex = g.texture("granite.png", lambda: tex_granite(512, random.Random(33)))
    granite_mr = g.texture("granite_mr.png", lambda: tex_metal_roughness(256, random.Random(34), 0.2, 0.45))
    tile_tex = g.texture("subway_tiles.png", lambda: tex_tiles(
        512, 512, 4, 8, random.Random(35), (0.85, 0.86, 0.84), (0.52, 0.52, 0.50), 3,
        variation=0.03, noise_amp=0.05, offset_rows=True))
    floor_tex = g.texture("floor_tiles.png", lambda: tex_tiles(
        512, 512, 2, 2, random.Random(36), [(0.58, 0.52, 0.46), (0.40, 0.36, 0.33)], (0.25, 0.24, 0.22), 4,
        variation=0.05, noise_amp=0.2))
    wall_tex = g.texture("wall_paint.png", lambda: tex_noise_color(
        256, random.Random(37), (0.80, 0.77, 0.70), (0.86, 0.83, 0.76), cells=16, octaves=4))
    leaf_tex = g.texture("leaf.png", lambda: tex_leaf(128, 256, random.Random(38)), wrap=CLAMP_TO_EDGE)
    clay_tex = g.texture("terracotta.png", lambda: tex_noise_color(
        256, random.Random(39), (0.66, 0.34, 0.20), (0.74, 0.42, 0.26), cells=16, octaves=5,
        grain=0.12, grain_rng=random.Random(40)))
    soil_tex = g.texture("soil.png", lambda: tex_noise_color(
        256, random.Random(41), (0.16, 0.11, 0.08), (0.30, 0.22, 0.16), cells=32, octaves=3,
        grain=0.5, grain_rng=random.Random(42)))

    oak = g.material("oak_doors", base_tex=oak_tex, roughness=0.45)
    carcass = g.material("cabinet_carcass", base=(0.62, 0.60, 0.56), roughness=0.6)
    block = g.material("butcher_block", base_tex=block_tex, roughness=0.55)
    granite = g.material("granite", base_tex=granite_tex, mr_tex=granite_mr, roughness=1.0)
    tiles = g.material("subway_tiles", base_tex=tile_tex, roughness=0.15)
    floor_m = g.material("floor_tiles", base_tex=floor_tex, roughness=0.5)
    wall_m = g.material("wall_paint", base_tex=wall_tex, roughness=0.9)
    plinth = g.material("plinth", base=(0.10, 0.10, 0.10), roughness=0.6)
    steel = g.material("polished_steel", base=(0.92, 0.92, 0.90), metallic=1.0, roughness=0.05)
    brushed = g.material("brushed_steel", base=(0.85, 0.85, 0.84), metallic=1.0, roughness=0.18)
    ceramic = g.material("ceramic_white", base=(0.85, 0.85, 0.82), roughness=0.12)
    clay = g.material("terracotta", base_tex=clay_tex, roughness=0.8)
    soil = g.material("soil", base_tex=soil_tex, roughness=1.0)
    stem_m = g.material("stems", base=(0.22, 0.26, 0.10), roughness=0.7, double_sided=True)
    leaf_mats = [g.material("leaves_%d" % k, base=tint, base_tex=leaf_tex, roughness=0.45, double_sided=True)
                 for k, tint in enumerate([(1.0, 1.0, 1.0), (0.8, 0.95, 0.75), (1.1, 1.05, 0.8)])]
    fruit_m = [g.material("orange", base=(0.85, 0.30, 0.02), roughness=0.35),
               g.material("apple_red", base=(0.55, 0.04, 0.03), roughness=0.25),
               g.material("apple_green", base=(0.35, 0.55, 0.06), roughness=0.25)]

    # Room shell.
    room = Geo("floor")
    room.face((-3.0, 0.0, WALL_Z), (6.0, 0, 0), (0, 0, 4.5), (6.0 / 0.8, 4.5 / 0.8))
    g.node("floor", g.mesh("floor", [(room, floor_m)]))
    wall = Geo("back_wall")
    wall.face((-3.0, 2.6, WALL_Z), (6.0, 0, 0), (0, -2.6, 0), (6.0 / 1.5, 2.6 / 1.5))
    g.node("back_wall", g.mesh("back_wall", [(wall, wall_m)]))
    splash = Geo("backsplash")
    splash.face((-2.1, 1.45, WALL_Z + 0.004), (4.2, 0, 0), (0, -0.55, 0), (4.2 / 0.6, 0.55 / 0.6))
    g.node("backsplash", g.mesh("backsplash", [(splash, tiles)]))

    # Base run: carcass, plinth, counter; seven doors with bow handles.
    x0, x1 = -2.1, 2.1
    base_front = -2.42
    body = Geo("base_carcass")
    body.box((x0, 0.10, WALL_Z), (x1, 0.86, base_front), faces="xXYZ")
    kick = Geo("plinth")
    kick.box((x0, 0.0, WALL_Z), (x1, 0.10, base_front - 0.05), faces="xXZ")
    counter = Geo("countertop")
    counter.box((x0 - 0.02, 0.86, WALL_Z), (x1 + 0.02, 0.90, base_front + 0.04), uv_per_m=1.0 / 0.6)
    g.node("base_carcass", g.mesh("base_carcass", [(body, carcass), (kick, plinth)]))
    g.node("countertop", g.mesh("countertop", [(counter, granite)]))

    # Wall run: carcass with a front pelmet that hides the light strip, seven doors.
    wall_front = -2.67
    wall_body = Geo("wall_carcass")
    wall_body.box((x0, 1.45, WALL_Z), (x1, 2.25, wall_front), faces="xXyYZ")
    pelmet = Geo("pelmet")
    pelmet.box((x0, 1.425, wall_front), (x1, 1.46, wall_front + 0.02), faces="xXyYZ")
    g.node("wall_carcass", g.mesh("wall_carcass", [(wall_body, carcass), (pelmet, carcass)]))

    unit = 0.6
    gap = 0.003
    base_door = Geo("base_door")
    base_door.box((-unit / 2 + gap, 0.0, 0.0), (unit / 2 - gap, 0.74, 0.02))
    wall_door = Geo("wall_door")
    wall_door.box((-unit / 2 + gap, 0.0, 0.0), (unit / 2 - gap, 0.78, 0.02))
    base_door_mesh = g.mesh("base_door", [(base_door, oak)])
    wall_door_mesh = g.mesh("wall_door", [(wall_door, oak)])
    bow_mesh = g.mesh("bow_handle", [(bow_handle_geo("bow_handle"), steel)])
    d_mesh = g.mesh("d_handle", [(d_handle_geo("d_handle"), steel)])

    base_run = g.node("base_doors", t=(0.0, 0.11, base_front))
    wall_run = g.node("wall_doors", t=(0.0, 1.46, wall_front))
    n_units = 7
    for k in range(n_units):
        xc = x0 + unit * (k + 0.5)
        door = g.node("base_door_%d" % (k + 1), base_door_mesh, t=(xc, 0.0, 0.0), parent=base_run)
        g.node("base_handle_%d" % (k + 1), bow_mesh, t=(0.0, 0.64, 0.02), parent=door)
        door = g.node("wall_door_%d" % (k + 1), wall_door_mesh, t=(xc, 0.0, 0.0), parent=wall_run)
        side = 1.0 if k % 2 == 0 else -1.0
        # hinge side alternates, so the handles sit at alternate outer edges near the bottom
        g.node("wall_handle_%d" % (k + 1), d_mesh, t=(side * 0.24, 0.15, 0.02), parent=door)

    # Counter props: a fruit bowl, a steel kettle, a cutting board leaning on the tiles.
    bowl = Geo("bowl")
    bowl.lathe([(0.0, 0.0), (0.05, 0.0), (0.055, 0.004), (0.11, 0.06), (0.135, 0.085), (0.14, 0.09),
                (0.132, 0.092), (0.126, 0.085), (0.10, 0.06), (0.045, 0.016), (0.0, 0.012)], 64)
    bowl_node = g.node("fruit_bowl", g.mesh("fruit_bowl", [(bowl, ceramic)]), t=(0.50, 0.90, -2.74))
    fruit = g.geometry(_sphere_geo("fruit", 1.0, 40, 20))
    fruit_meshes = [g.mesh("fruit_%d" % k, [(fruit, m)]) for k, m in enumerate(fruit_m)]
    for k, (fx, fy, fz, fr, kind) in enumerate([(-0.045, 0.062, 0.025, 0.038, 0), (0.05, 0.062, 0.02, 0.036, 1),
                                               (0.0, 0.062, -0.05, 0.037, 2), (0.045, 0.118, -0.02, 0.035, 0),
                                               (-0.04, 0.115, -0.03, 0.036, 1), (0.005, 0.125, 0.035, 0.034, 2)]):
        g.node("fruit_%d" % (k + 1), fruit_meshes[kind], t=(fx, fy, fz), s=(fr, fr, fr), parent=bowl_node)
    kettle = Geo("kettle")
    kettle.lathe([(0.0, 0.0), (0.085, 0.0), (0.095, 0.012), (0.10, 0.06), (0.096, 0.12), (0.08, 0.17),
                  (0.05, 0.195), (0.045, 0.2), (0.012, 0.205), (0.012, 0.225), (0.0, 0.228)], 64)
    kettle.tube([(0.0, 0.19, 0.04), (0.0, 0.26, 0.045), (0.0, 0.285, 0.0), (0.0, 0.26, -0.045),
                 (0.0, 0.19, -0.04)], 0.008, 16, closed_ends=True)
    spout = [(0.09, 0.05, 0.0), (0.13, 0.09, 0.0), (0.155, 0.14, 0.0), (0.17, 0.16, 0.0)]
    kettle.tube(spout, 0.014, 20, closed_ends=True, radius_end=0.007, up_hint=(0.0, 0.0, 1.0))
    g.node("kettle", g.mesh("kettle", [(kettle, brushed)]), t=(1.05, 0.90, -2.72),
           r=quat_axis_angle((0, 1, 0), math.radians(-120.0)))
    board = Geo("cutting_board")
    board.box((-0.2, 0.0, 0.0), (0.2, 0.32, 0.02), uv_per_m=1.6)
    g.node("cutting_board", g.mesh("cutting_board", [(board, block)]), t=(-0.05, 0.9, WALL_Z + 0.075),
           r=quat_axis_angle((1, 0, 0), math.radians(-12.0)))

    # Foreground: the end of an island (butcher block top) carrying the plant pot.
    island = Geo("island")
    island.box((-1.4, 0.0, -1.2), (0.6, 0.04, -0.35), uv_per_m=1.0)
    island_body = Geo("island_body")
    island_body.box((-1.35, -0.86, -1.15), (0.55, 0.0, -0.40), faces="xXzZ")
    g.node("island", g.mesh("island", [(island, block), (island_body, carcass)]), t=(0.0, 0.86, 0.0))
    pot = Geo("pot")
    pot.lathe([(0.0, 0.0), (0.062, 0.0), (0.066, 0.004), (0.088, 0.15), (0.095, 0.152), (0.098, 0.166),
               (0.098, 0.176), (0.086, 0.176), (0.084, 0.16)], 48)
    soil_geo = Geo("soil")
    soil_geo.lathe([(0.085, 0.152), (0.05, 0.157), (0.0, 0.159)], 48)
    pot_node = g.node("plant", g.mesh("pot", [(pot, clay), (soil_geo, soil)]), t=(-0.19, 0.90, -0.72),
                      r=quat_axis_angle((0, 1, 0), math.radians(20.0)))
    stems, leaf_geos, n_leaves = plant_geometry(random.Random(3001), 0.155)
    prims = [(stems, stem_m)] + [(lg, leaf_mats[k]) for k, lg in enumerate(leaf_geos)]
    g.node("plant_foliage", g.mesh("plant_foliage", prims), parent=pot_node)
    g.notes.append("%d leaves" % n_leaves)

    # Lights: strip under the wall cabinets, a ceiling panel, a warm point light, a spot.
    strip = g.area_light_material("led_strip", (1.0, 0.93, 0.82), STRIP_KITCHEN)
    g.node("led_strip", g.mesh("led_strip", [(emissive_quad_geo("led_strip", 3.9, 0.03), strip)]),
           t=(0.0, 1.448, wall_front - 0.06), r=quat_look((0.0, -1.0, 0.0), up=(0.0, 0.0, -1.0)))
    panel = g.area_light_material("ceiling_panel", (1.0, 0.98, 0.95), PANEL_KITCHEN)
    g.node("ceiling_panel", g.mesh("ceiling_panel", [(emissive_quad_geo("ceiling_panel", 0.7, 0.7), panel)]),
           t=(0.0, 2.55, -1.5), r=quat_look((0.0, -1.0, 0.0), up=(0.0, 0.0, -1.0)))
    g.light("warm_point", "point", (1.0, 0.85, 0.65), POINT_KITCHEN, t=(-1.1, 2.3, -1.3))
    g.light("counter_spot", "spot", (1.0, 0.95, 0.9), SPOT_KITCHEN, t=(1.0, 2.5, -1.5),
            direction=(0.0, -1.6, -0.95), inner=math.radians(10.0), outer=math.radians(16.0))

    eye = (0.05, 1.48, 0.0)
    target = (0.15, 1.12, -2.6)
    yfov = 34.0
    fwd = vnorm(vsub(target, eye))
    focus_point = (0.15, 0.80, base_front + 0.02)   # the base door fronts (handles just in front)
    plant_centre = (-0.19, 1.12, -0.72)
    fstop = fstop_for_blur(vdot(vsub(plant_centre, eye), fwd), vdot(vsub(focus_point, eye), fwd), yfov, 24.0)
    g.camera("camera", eye, target, yfov, focus_point, fstop)
    return g


def tex_granite(size, rng):
    """Speckled grey-brown granite: mottled base plus dark and light grains of a few texels."""
    tex = Tex(size, size)
    base = fbm(rng, size, size, 16, 5)
    grain = fbm(rng, size, size, 128, 2)
    grain2 = fbm(rng, size, size, 96, 2)
    for i in range(size * size):
        c = mix3((0.36, 0.33, 0.31), (0.52, 0.48, 0.44), base[i])
        if grain[i] > 0.68:
            c = (0.08, 0.07, 0.07)
        elif grain2[i] > 0.72:
            c = (0.82, 0.78, 0.74)
        elif grain2[i] < 0.25:
            c = mix3(c, (0.45, 0.30, 0.24), 0.6)
        tex.set(i, c)
    return tex


# ----------------------------------------------------------------------------------------------
# Scene 4: default. A row of seven objects receding along a checkered floor from 0.8 m to
# 8 m: the first thing a newcomer sees, so the blur of the near and far objects is obvious.

AREA_DEFAULT = 30.0
POINT_DEFAULT = 55.0


def tex_hex_backdrop(size, rng):
    """Soft-coloured hexagon mosaic with dark seams (offset rows of cells, tileable)."""
    tex = Tex(size, size)
    noise = fbm(rng, size, size, 8, 4)
    cols, rows = 8, 12  # cells per tile; rows is even so the offset pattern tiles
    palette = [(0.80, 0.55, 0.45), (0.55, 0.68, 0.80), (0.85, 0.78, 0.55), (0.62, 0.78, 0.62),
               (0.78, 0.62, 0.78), (0.88, 0.86, 0.82)]
    colour = [[vmul(palette[rng.randrange(len(palette))], 0.9 + 0.15 * rng.random())
               for _ in range(cols)] for _ in range(rows)]
    sx = size / cols
    sy = size / rows
    for y in range(size):
        r0 = int(math.floor(y / sy))
        for x in range(size):
            # nearest and second-nearest cell centres (a Voronoi of offset rows is hexagonal)
            d1 = d2 = None
            key = None
            for r in (r0 - 1, r0, r0 + 1):
                off = 0.5 if (r & 1) else 0.0
                c0 = int(math.floor(x / sx - off))
                for c in (c0 - 1, c0, c0 + 1):
                    dx = x - (c + off + 0.5) * sx
                    dy = (y - (r + 0.5) * sy) * 1.15
                    d = dx * dx + dy * dy
                    if d1 is None or d < d1:
                        d2, d1, key = d1, d, (r % rows, c % cols)
                    elif d2 is None or d < d2:
                        d2 = d
            c = colour[key[0]][key[1]]
            if math.sqrt(d2) - math.sqrt(d1) < 2.5:
                c = vmul(c, 0.45)
            tex.set(y * size + x, vmul(c, 0.92 + 0.16 * noise[y * size + x]))
    return tex


def build_default():
    g = Gltf("default")
    floor_tex = g.texture("floor_checker.png", lambda: tex_checker(
        512, 8, (0.80, 0.78, 0.72), (0.28, 0.32, 0.40), random.Random(41), 0.10))
    floor_mr = g.texture("floor_checker_mr.png", lambda: tex_checker(
        512, 8, (1.0, 0.35, 0.0), (1.0, 0.75, 0.0)))
    back_tex = g.texture("backdrop_hex.png", lambda: tex_hex_backdrop(512, random.Random(42)),
                         wrap=MIRRORED_REPEAT)
    text_tex = g.texture("cube_text.png", lambda: tex_glyphs(512, random.Random(43)))
    mosaic_tex = g.texture("cube_mosaic.png", lambda: tex_mosaic(
        512, 8, random.Random(44), [(0.90, 0.35, 0.25), (0.95, 0.82, 0.30), (0.30, 0.55, 0.85),
                                    (0.35, 0.75, 0.45), (0.92, 0.90, 0.86)], grout=(0.15, 0.15, 0.17)))

    # roughness comes from the texture's G channel times roughnessFactor 1
    floor_mat = g.material("floor_checker", base_tex=floor_tex, mr_tex=floor_mr, roughness=1.0)
    back_mat = g.material("backdrop", base_tex=back_tex, roughness=0.85)
    floor = Geo("floor")
    floor.face((-5.0, 0.0, -10.5), (10.0, 0, 0), (0, 0, 12.0), (10.0 / 2.0, 12.0 / 2.0))
    g.node("floor", g.mesh("floor", [(floor, floor_mat)]))
    back = Geo("backdrop")
    back.face((-6.0, 5.0, -10.5), (12.0, 0, 0), (0, -5.0, 0), (12.0 / 2.5, 5.0 / 2.5))
    g.node("backdrop", g.mesh("backdrop", [(back, back_mat)]))

    sphere = g.geometry(_sphere_geo("sphere", 1.0, 96, 48))
    cube = g.geometry(unit_cube_geo("cube"))
    torus = Geo("torus")
    torus.torus((0.0, 0.0, 0.0), 0.20, 0.07, 128, 48, axis="z")

    mats = {
        "red": g.material("red_clay", base=(0.75, 0.12, 0.08), roughness=0.7),
        "text": g.material("paper_cube", base_tex=text_tex, roughness=0.6),
        "glossy": g.material("glossy_blue", base=(0.08, 0.22, 0.70), roughness=0.1),
        "gold": g.material("gold", base=(1.0, 0.78, 0.34), metallic=1.0, roughness=0.25),
        "chrome": g.material("chrome", base=(0.95, 0.95, 0.95), metallic=1.0, roughness=0.05),
        "mosaic": g.material("mosaic_cube", base_tex=mosaic_tex, roughness=0.5),
        "orange": g.material("orange_matte", base=(0.90, 0.45, 0.08), roughness=0.55),
    }
    # (name, geometry, material, centre, scale, yaw deg)
    row = [("red_sphere", sphere, "red", (-0.24, 0.16, -0.85), 0.16, 0.0),
           ("text_cube", cube, "text", (0.34, 0.12, -1.50), 0.24, 30.0),
           ("glossy_sphere", sphere, "glossy", (-0.18, 0.20, -2.30), 0.20, 0.0),
           ("gold_torus", torus, "gold", (0.45, 0.27, -3.30), 1.0, -35.0),
           ("chrome_sphere", sphere, "chrome", (-0.95, 0.28, -4.60), 0.28, 0.0),
           ("mosaic_cube", cube, "mosaic", (1.45, 0.22, -6.10), 0.44, 20.0),
           ("orange_sphere", sphere, "orange", (0.10, 0.36, -8.30), 0.36, 0.0)]
    centres = []
    for name, geom, mat, centre, scale, yaw in row:
        mesh = g.mesh(name, [(geom, mats[mat])])
        g.node(name, mesh, t=centre, r=quat_axis_angle((0, 1, 0), math.radians(yaw)) if yaw else None,
               s=(scale, scale, scale) if scale != 1.0 else None)
        centres.append(centre)

    panel = g.area_light_material("area_light", (1.0, 0.98, 0.95), AREA_DEFAULT)
    quad = g.mesh("area_light", [(emissive_quad_geo("area_light", 1.2, 0.8), panel)])
    g.node("area_light", quad, t=(0.8, 2.6, 0.4), r=quat_look((-0.6, -2.0, -3.0)))
    g.light("warm_point_light", "point", (1.0, 0.78, 0.52), POINT_DEFAULT, t=(-1.2, 3.0, -6.0))

    eye = (0.0, 0.45, 0.0)
    target = (0.1, 0.22, -4.0)
    yfov = 32.0
    fwd = vnorm(vsub(target, eye))
    depth = [vdot(vsub(c, eye), fwd) for c in centres]
    fstop = fstop_for_blur(depth[0], depth[2], yfov, 26.0)
    g.camera("camera", eye, target, yfov, centres[2], fstop)
    return g


def _sphere_geo(name, radius, nu, nv):
    geo = Geo(name)
    geo.sphere((0.0, 0.0, 0.0), radius, nu, nv)
    return geo


# ----------------------------------------------------------------------------------------------
# Reading the written glTF back (independently of the builder) for the summary and --preview.

def _mat_trs(node):
    t = node.get("translation", [0.0, 0.0, 0.0])
    x, y, z, w = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
    s = node.get("scale", [1.0, 1.0, 1.0])
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    m = [[r[i][j] * s[j] for j in range(3)] + [t[i]] for i in range(3)]
    m.append([0.0, 0.0, 0.0, 1.0])
    if "matrix" in node:
        c = node["matrix"]
        m = [[c[j * 4 + i] for j in range(4)] for i in range(4)]
    return m


def _mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def _normal_matrix(m):
    """Cofactor matrix of the 3x3 part: proportional to its inverse transpose."""
    a = [row[:3] for row in m[:3]]
    c = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            i1, i2 = [k for k in range(3) if k != i]
            j1, j2 = [k for k in range(3) if k != j]
            c[i][j] = (a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]) * (1 if (i + j) % 2 == 0 else -1)
    return c


class LoadedScene:
    def __init__(self, path):
        self.path = path
        self.folder = os.path.dirname(path)
        with open(path, "rb") as f:
            self.doc = json.loads(f.read().decode("ascii"))
        doc = self.doc
        with open(os.path.join(self.folder, doc["buffers"][0]["uri"]), "rb") as f:
            self.bin = f.read()
        assert len(self.bin) == doc["buffers"][0]["byteLength"]
        self.instances = []   # (node name, mesh index, world matrix)
        self.camera = None
        self.lights = []
        self._walk(doc["scenes"][doc["scene"]]["nodes"], [[float(i == j) for j in range(4)] for i in range(4)])
        self._acc_cache = {}
        self._tex_cache = {}

    def _walk(self, nodes, parent):
        for idx in nodes:
            node = self.doc["nodes"][idx]
            m = _mat_mul(parent, _mat_trs(node))
            if "mesh" in node:
                self.instances.append((node.get("name", ""), node["mesh"], m))
            if "camera" in node:
                cam = self.doc["cameras"][node["camera"]]
                self.camera = {"matrix": m, "yfov": cam["perspective"]["yfov"],
                               "znear": cam["perspective"]["znear"],
                               "focus": cam["extras"]["fdof"]["focus_distance"],
                               "fstop": cam["extras"]["fdof"]["fstop"]}
            ext = node.get("extensions", {}).get("KHR_lights_punctual")
            if ext is not None:
                lt = self.doc["extensions"]["KHR_lights_punctual"]["lights"][ext["light"]]
                pos = (m[0][3], m[1][3], m[2][3])
                direction = vnorm((-m[0][2], -m[1][2], -m[2][2]))
                self.lights.append((lt, pos, direction))
            self._walk(node.get("children", []), m)

    def accessor(self, index):
        if index in self._acc_cache:
            return self._acc_cache[index]
        acc = self.doc["accessors"][index]
        view = self.doc["bufferViews"][acc["bufferView"]]
        ncomp = {"SCALAR": 1, "VEC2": 2, "VEC3": 3}[acc["type"]]
        code = {FLOAT: "f", UNSIGNED_INT: "I"}[acc["componentType"]]
        start = view["byteOffset"] + acc.get("byteOffset", 0)
        count = acc["count"] * ncomp
        a = array.array(code)
        a.frombytes(self.bin[start:start + count * 4])
        if sys.byteorder != "little":
            a.byteswap()
        vals = list(a)
        out = vals if ncomp == 1 else [tuple(vals[i:i + ncomp]) for i in range(0, count, ncomp)]
        self._acc_cache[index] = out
        return out

    def triangle_count(self):
        total = 0
        for _, mesh, _ in self.instances:
            for prim in self.doc["meshes"][mesh]["primitives"]:
                total += self.doc["accessors"][prim["indices"]]["count"] // 3
        return total

    def camera_frame(self):
        m = self.camera["matrix"]
        eye = (m[0][3], m[1][3], m[2][3])
        right = vnorm((m[0][0], m[1][0], m[2][0]))
        up = vnorm((m[0][1], m[1][1], m[2][1]))
        fwd = vnorm((-m[0][2], -m[1][2], -m[2][2]))
        return eye, right, up, fwd

    def texture(self, index):
        """(w, h, linear float rgb list, wrap) for a texture; sRGB decode is the caller's job."""
        if index in self._tex_cache:
            return self._tex_cache[index]
        tex = self.doc["textures"][index]
        img = self.doc["images"][tex["source"]]
        wrap = self.doc["samplers"][tex["sampler"]]["wrapS"]
        with open(os.path.join(self.folder, img["uri"]), "rb") as f:
            w, h, data = png_decode(f.read())
        self._tex_cache[index] = (w, h, data, wrap)
        return self._tex_cache[index]

    def world_prims(self):
        """Yields (instance name, material index, world positions, world normals, uvs, indices)."""
        for name, mesh, m in self.instances:
            nm = _normal_matrix(m)
            for prim in self.doc["meshes"][mesh]["primitives"]:
                pos = self.accessor(prim["attributes"]["POSITION"])
                nrm = self.accessor(prim["attributes"]["NORMAL"])
                uvs = self.accessor(prim["attributes"]["TEXCOORD_0"])
                idx = self.accessor(prim["indices"])
                wp = [(m[0][0] * x + m[0][1] * y + m[0][2] * z + m[0][3],
                       m[1][0] * x + m[1][1] * y + m[1][2] * z + m[1][3],
                       m[2][0] * x + m[2][1] * y + m[2][2] * z + m[2][3]) for x, y, z in pos]
                wn = [vnorm((nm[0][0] * x + nm[0][1] * y + nm[0][2] * z,
                             nm[1][0] * x + nm[1][1] * y + nm[1][2] * z,
                             nm[2][0] * x + nm[2][1] * y + nm[2][2] * z)) for x, y, z in nrm]
                yield name, prim["material"], wp, wn, uvs, idx


def srgb_to_linear(c):
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def linear_to_srgb(c):
    c = clamp01(c)
    return c * 12.92 if c <= 0.0031308 else 1.055 * c ** (1.0 / 2.4) - 0.055


_SRGB_LUT = [srgb_to_linear(i / 255.0) for i in range(256)]


def scene_report(scene):
    """Per-instance depth ranges along the view axis and blur at the default lens."""
    eye, right, up, fwd = scene.camera_frame()
    cam = scene.camera
    rows = []
    for name, mat, wp, wn, uvs, idx in scene.world_prims():
        depths = [vdot(vsub(p, eye), fwd) for p in wp]
        lo, hi = min(depths), max(depths)
        mid = vdot(vsub(tuple(sum(p[k] for p in wp) / len(wp) for k in range(3)), eye), fwd)
        coc = coc_px(mid, cam["focus"], cam["yfov"], cam["fstop"]) if mid > 0.05 else float("nan")
        rows.append((name, len(idx) // 3, lo, hi, mid, coc))
    return rows


# ----------------------------------------------------------------------------------------------
# --preview: a pinhole z-buffer rasteriser with direct lighting and no shadows. It is a check
# of composition and exposure only (point/spot/area lights, Lambert + a GGX highlight).

def _sample_tex(scene, tex_index, uv):
    w, h, data, wrap = scene.texture(tex_index)
    u, v = uv
    if wrap == CLAMP_TO_EDGE:
        u, v = clamp01(u), clamp01(v)
    elif wrap == MIRRORED_REPEAT:
        u = u % 2.0
        v = v % 2.0
        u = 2.0 - u if u > 1.0 else u
        v = 2.0 - v if v > 1.0 else v
    else:
        u, v = u % 1.0, v % 1.0
    x = min(int(u * w), w - 1)
    y = min(int(v * h), h - 1)
    i = (y * w + x) * 3
    return data[i], data[i + 1], data[i + 2]


def render_preview(scene, out_png, width=400, height=300):
    eye, right, up, fwd = scene.camera_frame()
    cam = scene.camera
    tan_y = math.tan(cam["yfov"] / 2.0)
    tan_x = tan_y * width / height
    znear = cam["znear"]
    inf = float("inf")
    zbuf = [inf] * (width * height)
    gbuf = [None] * (width * height)
    mats = scene.doc["materials"]

    emit_samples = []  # (position, normal, radiance rgb, area)
    covers = []
    names = []
    for name, mat, wp, wn, uvs, idx in scene.world_prims():
        inst = len(covers)
        cover = set()
        covers.append(cover)
        names.append(name)
        m = mats[mat]
        if "emissiveFactor" in m:
            strength = m.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
            le = [c * strength for c in m["emissiveFactor"]]
            for k in range(0, len(idx), 3):
                a, b, c = wp[idx[k]], wp[idx[k + 1]], wp[idx[k + 2]]
                cr = vcross(vsub(b, a), vsub(c, a))
                area = 0.5 * vlen(cr)
                nrm = vnorm(cr)
                if vdot(nrm, wn[idx[k]]) < 0.0:
                    nrm = vmul(nrm, -1.0)
                edge = max(vlen(vsub(b, a)), vlen(vsub(c, a)), vlen(vsub(c, b)))
                min_edge = min(vlen(vsub(b, a)), vlen(vsub(c, a)), vlen(vsub(c, b)))
                n = max(1, min(int(math.ceil(edge / 0.25)), 16 if edge > 8.0 * min_edge else 4))
                # n^2 sub-triangles' centroids, each with area/n^2
                for i in range(n):
                    for j in range(n - i):
                        for flip in (0, 1):
                            if flip and i + j >= n - 1:
                                continue
                            if flip:
                                u1, v1 = (i + 2 / 3) / n, (j + 2 / 3) / n
                            else:
                                u1, v1 = (i + 1 / 3) / n, (j + 1 / 3) / n
                            p = vadd(a, vadd(vmul(vsub(b, a), u1), vmul(vsub(c, a), v1)))
                            emit_samples.append((p, nrm, le, area / (n * n)))

        cam_v = [(vdot(vsub(p, eye), right), vdot(vsub(p, eye), up), vdot(vsub(p, eye), fwd)) for p in wp]
        for k in range(0, len(idx), 3):
            tri = idx[k:k + 3]
            zs = [cam_v[v][2] for v in tri]
            if max(zs) < znear:
                continue
            verts = [(cam_v[v], wp[v], wn[v], uvs[v]) for v in tri]
            if min(zs) < znear:
                verts = _clip_near(verts, znear)
                if len(verts) < 3:
                    continue
            scr = []
            for (cx, cy, cz), p, n, uv in verts:
                sx = (cx / (cz * tan_x) + 1.0) * 0.5 * width
                sy = (1.0 - cy / (cz * tan_y)) * 0.5 * height
                scr.append((sx, sy, 1.0 / cz, p, n, uv, cz))
            for t in range(1, len(scr) - 1):
                _raster_tri(scr[0], scr[t], scr[t + 1], width, height, zbuf, gbuf, mat, inst, cover)

    lights = scene.lights
    visible = [0] * len(covers)
    out = bytearray(width * height * 3)
    coc_img = bytearray(width * height * 3)
    lum = []
    for i in range(width * height):
        gb = gbuf[i]
        if gb is None:
            continue
        p, n, uv, mat, depth, inst = gb
        visible[inst] += 1
        m = mats[mat]
        pbr = m["pbrMetallicRoughness"]
        base = list(pbr["baseColorFactor"][:3])
        if "baseColorTexture" in pbr:
            r, g_, b = _sample_tex(scene, pbr["baseColorTexture"]["index"], uv)
            base = [base[0] * _SRGB_LUT[r], base[1] * _SRGB_LUT[g_], base[2] * _SRGB_LUT[b]]
        metallic = pbr.get("metallicFactor", 1.0)
        rough = pbr.get("roughnessFactor", 1.0)
        if "metallicRoughnessTexture" in pbr:
            _, gr, bm = _sample_tex(scene, pbr["metallicRoughnessTexture"]["index"], uv)
            rough *= gr / 255.0
            metallic *= bm / 255.0
        wo = vnorm(vsub(eye, p))
        if vdot(n, wo) < 0.0:
            n = vmul(n, -1.0)
        diffuse = [c * (1.0 - metallic) / math.pi for c in base]
        f0 = [0.04 + (c - 0.04) * metallic for c in base]
        alpha = max(rough * rough, 0.02)
        col = [0.0, 0.0, 0.0]
        if "emissiveFactor" in m:
            strength = m.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
            col = [c * strength for c in m["emissiveFactor"]]

        def add_light(wi, irr_rgb):
            cos_i = vdot(n, wi)
            if cos_i <= 0.0:
                return
            h = vnorm(vadd(wi, wo))
            nh = max(vdot(n, h), 0.0)
            d = alpha * alpha / (math.pi * (nh * nh * (alpha * alpha - 1.0) + 1.0) ** 2)
            fres = (1.0 - max(vdot(h, wo), 0.0)) ** 5
            nv = max(vdot(n, wo), 1e-3)
            a2 = alpha * alpha
            g1v = 2.0 * nv / (nv + math.sqrt(a2 + (1.0 - a2) * nv * nv))
            g1l = 2.0 * cos_i / (cos_i + math.sqrt(a2 + (1.0 - a2) * cos_i * cos_i))
            spec = d * g1v * g1l / (4.0 * nv * cos_i)
            for c in range(3):
                f = f0[c] + (1.0 - f0[c]) * fres
                col[c] += irr_rgb[c] * cos_i * (diffuse[c] * (1.0 - f) + f * spec)

        for lt, lp, ld in lights:
            inten = [c * lt["intensity"] for c in lt.get("color", [1.0, 1.0, 1.0])]
            if lt["type"] == "directional":
                add_light(vmul(ld, -1.0), inten)
                continue
            dv = vsub(lp, p)
            d2 = vdot(dv, dv)
            wi = vmul(dv, 1.0 / math.sqrt(d2))
            atten = 1.0
            if lt["type"] == "spot":
                cd = vdot(vmul(wi, -1.0), ld)
                inner = math.cos(lt["spot"]["innerConeAngle"])
                outer = math.cos(lt["spot"]["outerConeAngle"])
                atten = clamp01((cd - outer) / max(inner - outer, 1e-4)) ** 2
            add_light(wi, [c * atten / d2 for c in inten])
        for sp, sn, le, area in emit_samples:
            dv = vsub(sp, p)
            d2 = vdot(dv, dv)
            if d2 < 1e-8:
                continue
            wi = vmul(dv, 1.0 / math.sqrt(d2))
            cos_l = -vdot(sn, wi)
            if cos_l <= 0.0:
                continue
            add_light(wi, [c * area * cos_l / d2 for c in le])
        if "emissiveFactor" not in m:
            lum.append(0.2126 * col[0] + 0.7152 * col[1] + 0.0722 * col[2])
        out[i * 3:i * 3 + 3] = bytes(int(linear_to_srgb(c) * 255.0 + 0.5) for c in col)
        coc = coc_px(depth, cam["focus"], cam["yfov"], cam["fstop"], height)
        v = int(clamp01(coc / 30.0 * height / DESIGN_HEIGHT_PX) * 255)
        coc_img[i * 3:i * 3 + 3] = bytes((v, v, 255 if coc < 1.0 * height / DESIGN_HEIGHT_PX else v))
    with open(out_png, "wb") as f:
        f.write(png_encode(width, height, bytes(out)))
    with open(out_png[:-4] + "_coc.png", "wb") as f:
        f.write(png_encode(width, height, bytes(coc_img)))
    lum.sort()
    vis = {}
    for k, name in enumerate(names):
        if covers[k]:
            v = vis.get(name, (0, 0))
            vis[name] = (v[0] + visible[k], v[1] + len(covers[k]))
    if lum:
        q = lambda f: lum[min(len(lum) - 1, int(f * len(lum)))]
        clipped = sum(1 for v in lum if v > 1.0) / len(lum)
        return {"p10": q(0.1), "p50": q(0.5), "p90": q(0.9), "p99": q(0.99), "clipped": clipped,
                "covered": len(lum) / (width * height), "visibility": vis}
    return {}


def _clip_near(verts, znear):
    out = []
    n = len(verts)
    for k in range(n):
        a = verts[k]
        b = verts[(k + 1) % n]
        ina = a[0][2] >= znear
        inb = b[0][2] >= znear
        if ina:
            out.append(a)
        if ina != inb:
            t = (znear - a[0][2]) / (b[0][2] - a[0][2])
            out.append((vlerp(a[0], b[0], t), vlerp(a[1], b[1], t), vnorm(vlerp(a[2], b[2], t)),
                        (a[3][0] + (b[3][0] - a[3][0]) * t, a[3][1] + (b[3][1] - a[3][1]) * t)))
    return out


def _raster_tri(a, b, c, width, height, zbuf, gbuf, mat, inst=0, cover=None):
    ax, ay = a[0], a[1]
    bx, by = b[0], b[1]
    cx, cy = c[0], c[1]
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if area == 0.0:
        return
    x0 = max(int(math.floor(min(ax, bx, cx))), 0)
    x1 = min(int(math.ceil(max(ax, bx, cx))), width - 1)
    y0 = max(int(math.floor(min(ay, by, cy))), 0)
    y1 = min(int(math.ceil(max(ay, by, cy))), height - 1)
    if x0 > x1 or y0 > y1:
        return
    inv_area = 1.0 / area
    wa, wb, wc = a[2], b[2], c[2]
    for py in range(y0, y1 + 1):
        fy = py + 0.5
        for px in range(x0, x1 + 1):
            fx = px + 0.5
            l0 = ((bx - fx) * (cy - fy) - (by - fy) * (cx - fx)) * inv_area
            l1 = ((cx - fx) * (ay - fy) - (cy - fy) * (ax - fx)) * inv_area
            l2 = 1.0 - l0 - l1
            if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
                continue
            inv_z = l0 * wa + l1 * wb + l2 * wc
            z = 1.0 / inv_z
            i = py * width + px
            if cover is not None:
                cover.add(i)
            if z >= zbuf[i]:
                continue
            zbuf[i] = z
            k0, k1, k2 = l0 * wa * z, l1 * wb * z, l2 * wc * z
            p = tuple(k0 * a[3][j] + k1 * b[3][j] + k2 * c[3][j] for j in range(3))
            n = vnorm(tuple(k0 * a[4][j] + k1 * b[4][j] + k2 * c[4][j] for j in range(3)))
            uv = (k0 * a[5][0] + k1 * b[5][0] + k2 * c[5][0], k0 * a[5][1] + k1 * b[5][1] + k2 * c[5][1])
            gbuf[i] = (p, n, uv, mat, z, inst)


# ----------------------------------------------------------------------------------------------

BUILDERS = {"cubes": "build_cubes", "snooker": "build_snooker", "kitchen": "build_kitchen",
            "default": "build_default"}


def generate(out_root, names, verbose=True):
    """Writes the named scenes under out_root; returns {scene: [file names]}."""
    written = {}
    for name in names:
        builder = globals().get(BUILDERS[name])
        if builder is None:
            continue
        g = builder()
        folder = os.path.join(out_root, name)
        if os.path.isdir(folder):
            shutil.rmtree(folder)
        written[name] = g.write(folder)
        if verbose:
            size = sum(os.path.getsize(os.path.join(folder, f)) for f in written[name])
            tris = sum(g.mesh_tris[g.doc["nodes"][i]["mesh"]] for i in range(len(g.doc["nodes"]))
                       if "mesh" in g.doc["nodes"][i])
            ci = g.camera_info
            print("%-8s %7d triangles  %5.2f MB  yfov %.2f deg  focus %.3f m  f/%.1f%s" % (
                name, tris, size / 1e6, math.degrees(ci["yfov"]), ci["focus"], ci["fstop"],
                "".join("  " + n for n in g.notes)))
    return written


def compare_trees(a_root, b_root):
    """Relative paths that differ (content, or present in only one tree)."""
    def listing(root):
        out = set()
        for dirpath, _, files in os.walk(root):
            for f in files:
                out.add(os.path.relpath(os.path.join(dirpath, f), root))
        return out

    a, b = listing(a_root), listing(b_root)
    diff = sorted(a ^ b)
    for rel in sorted(a & b):
        with open(os.path.join(a_root, rel), "rb") as fa, open(os.path.join(b_root, rel), "rb") as fb:
            if fa.read() != fb.read():
                diff.append(rel)
    return sorted(diff)


def main(argv=None):
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(repo, "assets", "scenes"),
                    help="output root (default: assets/scenes of this repository)")
    ap.add_argument("--check", action="store_true",
                    help="regenerate into a temporary folder and compare with --out; exit 1 on any difference")
    ap.add_argument("--only", nargs="*", choices=SCENE_NAMES, help="only these scenes")
    ap.add_argument("--preview", metavar="DIR",
                    help="after writing, rasterise each scene from its camera into DIR/<scene>.png")
    ap.add_argument("--report", action="store_true", help="print per-object depth and blur tables")
    args = ap.parse_args(argv)
    names = args.only if args.only else list(SCENE_NAMES)

    if args.check:
        with tempfile.TemporaryDirectory(prefix="fdof_scenes_") as tmp:
            generate(tmp, names, verbose=False)
            diffs = []
            for name in names:
                committed = os.path.join(args.out, name)
                if not os.path.isdir(committed):
                    diffs.append(os.path.join(name, "(missing)"))
                    continue
                diffs += [os.path.join(name, d) for d in compare_trees(committed, os.path.join(tmp, name))]
        if diffs:
            print("make_scenes --check: %d file(s) differ from the committed output in %s:" % (len(diffs), args.out))
            for d in diffs:
                print("  " + d)
            return 1
        print("make_scenes --check: %s matches the generator (%s)" % (args.out, ", ".join(names)))
        return 0

    generate(args.out, names)
    for name in names:
        path = os.path.join(args.out, name, name + ".gltf")
        if not os.path.exists(path):
            continue
        if args.report:
            scene = LoadedScene(path)
            print("\n%s: %d triangles; per instance: tris, depth min..max, centre depth, blur at centre" % (
                name, scene.triangle_count()))
            for row in scene_report(scene):
                print("  %-28s %7d  %6.2f..%6.2f m  %6.2f m  %6.1f px" % row)
        if args.preview:
            os.makedirs(args.preview, exist_ok=True)
            scene = LoadedScene(path)
            stats = render_preview(scene, os.path.join(args.preview, name + ".png"))
            print("preview %-8s luminance p10 %.3f p50 %.3f p90 %.3f p99 %.3f clipped %.4f covered %.2f" % (
                name, stats.get("p10", 0), stats.get("p50", 0), stats.get("p90", 0), stats.get("p99", 0),
                stats.get("clipped", 0), stats.get("covered", 0)))
            if args.report:
                for inst, (seen, total) in sorted(stats.get("visibility", {}).items()):
                    print("  visible %-28s %6d px of %6d in frame (%3.0f%%)" % (inst, seen, total, 100.0 * seen / total))
    return 0


if __name__ == "__main__":
    sys.exit(main())
