#!/usr/bin/env python3
"""Converts a Cyberware head of Debian's inventor-data to OBJ + MTL + PNG (stdlib only).

Input: the ASCII form of `usr/share/inventor/data/models/CyberHeads/<name>.iv` (binary Open
Inventor 2.0; `ivcat` from inventor-clients prints it as ASCII 2.1). The scene holds
  Material { diffuseColor [...] }          one RGB per vertex (PER_VERTEX_INDEXED)
  Texture2 { image W H C 0xRRGGBB ... }    the colour texture, rows bottom to top (SoSFImage)
  TextureCoordinate2 { point [...] }       one (s, t) per vertex, t up
  Coordinate3 { point [...] }              positions in metres
  QuadMesh { verticesPerColumn R verticesPerRow C }  an R by C grid, row-major
(the Material/Texture groups sit under a Switch with whichChild -1, but the data are there).

Output: `<out>.obj` with `v x y z r g b` (per-vertex colour in [0, 1], the common extension),
`vt s t` per vertex (OBJ and Inventor both have t up, so UVs are copied unchanged), triangles
`f a/a b/b c/c` (each grid quad split along the same diagonal), `mtllib <out>.mtl`;
`<out>.mtl` naming `<out>.png` as map_Kd; `<out>.png` the texture with the top row first.
Triangles are oriented so normals point away from the vertical axis through the centroid
(outward); the script checks that and reports the fraction of outward-facing triangles.

usage: inventor_head_to_obj.py IN_ASCII.iv OUT_BASENAME   (writes OUT.obj, OUT.mtl, OUT.png)
"""
import os
import re
import struct
import sys
import zlib


def fail(msg):
    sys.exit("inventor_head_to_obj: " + msg)


def numbers_in_brackets(text, after):
    m = re.search(after + r"\s*\[([^\]]*)\]", text)
    if not m:
        fail("no %s [...] field" % after.replace("\\s*", " ").replace("\\b", ""))
    return [float(x) for x in m.group(1).replace(",", " ").split()]


def write_png(path, width, height, rows):
    """rows: list of `height` bytes objects of width*3 RGB bytes, top row first."""
    raw = b"".join(b"\x00" + r for r in rows)

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path + ".tmp", "wb") as f:
        f.write(png)
    os.replace(path + ".tmp", path)


def main():
    if len(sys.argv) != 3:
        fail("usage: inventor_head_to_obj.py IN_ASCII.iv OUT_BASENAME")
    src, out = sys.argv[1], sys.argv[2]
    text = open(src, encoding="ascii", errors="replace").read()
    if not text.startswith("#Inventor V2"):
        fail("%s is not an ASCII Open Inventor 2.x file (run it through ivcat)" % src)
    name = os.path.basename(out)

    coord = numbers_in_brackets(text, r"Coordinate3\s*\{\s*point")
    uv = numbers_in_brackets(text, r"TextureCoordinate2\s*\{\s*point")
    colors = numbers_in_brackets(text, r"diffuseColor")
    m = re.search(r"QuadMesh\s*\{[^}]*verticesPerColumn\s+(\d+)[^}]*verticesPerRow\s+(\d+)", text)
    if not m:
        fail("no QuadMesh with verticesPerColumn/verticesPerRow")
    rows, cols = int(m.group(1)), int(m.group(2))
    nv = rows * cols
    if len(coord) != 3 * nv:
        fail("%d coordinates for a %dx%d grid" % (len(coord) // 3, rows, cols))
    if len(uv) != 2 * nv:
        fail("%d texture coordinates for %d vertices" % (len(uv) // 2, nv))
    if len(colors) != 3 * nv:
        fail("%d colours for %d vertices" % (len(colors) // 3, nv))
    V = [coord[3 * i:3 * i + 3] for i in range(nv)]
    UV = [uv[2 * i:2 * i + 2] for i in range(nv)]
    C = [colors[3 * i:3 * i + 3] for i in range(nv)]

    # Pixels are integers, usually hex (0xRRGGBB) but ivcat prints black as a plain 0.
    mi = re.search(r"image\s+(\d+)\s+(\d+)\s+(\d+)\s+((?:(?:0x[0-9a-fA-F]+|\d+)\s+)+)", text)
    if not mi:
        fail("no Texture2 image")
    w, h, nc = int(mi.group(1)), int(mi.group(2)), int(mi.group(3))
    pixels = [int(x, 0) for x in mi.group(4).split()]
    if nc != 3 or len(pixels) != w * h:
        fail("texture %dx%dx%d with %d pixels, expected 3 channels and %d pixels" % (w, h, nc, len(pixels), w * h))
    img_rows = []
    for y in range(h - 1, -1, -1):  # SoSFImage starts at the bottom row; PNG at the top
        r = pixels[y * w:(y + 1) * w]
        img_rows.append(bytes(b for p in r for b in ((p >> 16) & 255, (p >> 8) & 255, p & 255)))

    # Each quad (r, c)-(r, c+1)-(r+1, c+1)-(r+1, c) split into two triangles.
    tris = []
    for r in range(rows - 1):
        for c in range(cols - 1):
            a, b, d, e = r * cols + c, r * cols + c + 1, (r + 1) * cols + c + 1, (r + 1) * cols + c
            tris.append([a, b, d])
            tris.append([a, d, e])
    cx = sum(v[0] for v in V) / nv
    cz = sum(v[2] for v in V) / nv

    def outward(t):
        p0, p1, p2 = (V[i] for i in t)
        u = [p1[k] - p0[k] for k in range(3)]
        v = [p2[k] - p0[k] for k in range(3)]
        n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        mx, mz = (p0[0] + p1[0] + p2[0]) / 3 - cx, (p0[2] + p1[2] + p2[2]) / 3 - cz
        return n[0] * mx + n[2] * mz

    score = sum(1 if outward(t) > 0 else -1 if outward(t) < 0 else 0 for t in tris)
    if score < 0:
        tris = [[t[0], t[2], t[1]] for t in tris]
    n_out = sum(outward(t) > 0 for t in tris)
    if n_out < 0.9 * len(tris):
        fail("only %d of %d triangles face outward" % (n_out, len(tris)))

    write_png(out + ".png", w, h, img_rows)
    with open(out + ".mtl.tmp", "w", encoding="ascii", newline="\n") as f:
        f.write("# texture of the Cyberware head %s (inventor-data, LGPL-2+)\n" % name)
        f.write("newmtl %s\nKd 1 1 1\nmap_Kd %s.png\n" % (name, name))
    os.replace(out + ".mtl.tmp", out + ".mtl")
    with open(out + ".obj.tmp", "w", encoding="ascii", newline="\n") as f:
        f.write("# Cyberware colour laser scan '%s', %dx%d grid (%d vertices, %d triangles)\n" %
                (name, rows, cols, nv, len(tris)))
        f.write("# from Debian inventor-data, models/CyberHeads/%s.iv; Copyright (C) 2000 Silicon Graphics, Inc.\n" % name)
        f.write("# LGPL-2+ (see tests/data/LICENSES.md); generated by scripts/tools/inventor_head_to_obj.py\n")
        f.write("# units: metres, +y up; v x y z r g b (per-vertex colour), vt per vertex (t up)\n")
        f.write("mtllib %s.mtl\nusemtl %s\n" % (name, name))
        for v, c in zip(V, C):
            f.write("v %.6f %.6f %.6f %.6f %.6f %.6f\n" % (v[0], v[1], v[2], c[0], c[1], c[2]))
        for t in UV:
            f.write("vt %.6f %.6f\n" % (t[0], t[1]))
        for t in tris:
            f.write("f %d/%d %d/%d %d/%d\n" % (t[0] + 1, t[0] + 1, t[1] + 1, t[1] + 1, t[2] + 1, t[2] + 1))
    os.replace(out + ".obj.tmp", out + ".obj")
    print("inventor_head_to_obj: wrote %s.obj (%d vertices, %d triangles, %d%% outward%s), %s.png (%dx%d)" %
          (out, nv, len(tris), round(100.0 * n_out / len(tris)), ", flipped" if score < 0 else "", out, w, h))


if __name__ == "__main__":
    main()
