#!/usr/bin/env python3
"""Converts MediaPipe's canonical face mesh to OBJ (stdlib only).

Source: npm package @mediapipe/face_mesh 0.4.1657299874 (Apache-2.0). The file
`geometry_pipeline_metadata_landmarks.binarypb` is stored inside
`face_mesh_solution_packed_assets.data`; its byte range is listed in
`face_mesh_solution_packed_assets_loader.js`. It is a protobuf
(mediapipe.face_geometry.GeometryPipelineMetadata):

  field 1  canonical_mesh (Mesh3d, length-delimited)
     field 1  vertex_type     (varint, 0 = VERTEX_PT: x y z u v per vertex)
     field 2  primitive_type  (varint, 0 = TRIANGLE)
     field 3  vertex_buffer   (float; in this file one fixed32 record per value, not packed)
     field 4  index_buffer    (uint32; in this file one varint record per value, not packed)
  field 2  procrustes_landmark_basis (ignored here)

Both the packed (wire type 2) and unpacked encodings are accepted.

Positions are in centimetres with +y up and the face looking down +z (towards the viewer).
The stored (u, v) use image convention (v = 0 at the top row of the texture); OBJ puts
v = 0 at the bottom, so the OBJ gets vt = (u, 1 - v). With --uv-js the UVs are cross-checked
against `UV_COORDS` of @tensorflow-models/facemesh 0.0.5 (`dist/uv_coords.js`).

The script checks the counts (468 vertices, 898 triangles), that every edge is shared by at
most two triangles with opposite directions (consistent orientation), and that the summed
area vector points to +z (counter-clockwise seen from the viewer, i.e. outward normals);
triangles are flipped if it does not. It also checks that every triangle is counter-clockwise in
the (u, 1 - v) plane too, i.e. the texture is upright and not mirrored.

usage: mediapipe_face_to_obj.py PACKAGE_DIR OUT.obj [--uv-js uv_coords.js]
"""
import argparse
import json
import os
import re
import struct
import sys

EXPECTED_VERTICES = 468
EXPECTED_TRIANGLES = 898
EMBEDDED_NAME = "geometry_pipeline_metadata_landmarks.binarypb"


def fail(msg):
    sys.exit("mediapipe_face_to_obj: " + msg)


def varint(buf, pos):
    result, shift = 0, 0
    while True:
        if pos >= len(buf):
            fail("truncated varint at byte %d" % pos)
        b = buf[pos]
        pos += 1
        result |= (b & 0x7F) << shift
        shift += 7
        if b < 0x80:
            return result, pos


def fields(buf):
    """Yields (field number, wire type, value) of one protobuf message."""
    pos = 0
    while pos < len(buf):
        key, pos = varint(buf, pos)
        num, wire = key >> 3, key & 7
        if wire == 0:
            val, pos = varint(buf, pos)
        elif wire == 1:
            val, pos = buf[pos:pos + 8], pos + 8
        elif wire == 2:
            n, pos = varint(buf, pos)
            if pos + n > len(buf):
                fail("length %d at byte %d runs past the message end" % (n, pos))
            val, pos = buf[pos:pos + n], pos + n
        elif wire == 5:
            val, pos = buf[pos:pos + 4], pos + 4
        else:
            fail("unsupported wire type %d at byte %d" % (wire, pos))
        yield num, wire, val


def embedded_range(loader_js):
    text = open(loader_js, encoding="utf-8").read()
    m = re.search(r'"filename"\s*:\s*"[^"]*' + re.escape(EMBEDDED_NAME) +
                  r'"\s*,\s*"start"\s*:\s*(\d+)\s*,\s*"end"\s*:\s*(\d+)', text)
    if not m:
        fail("%s not listed in %s" % (EMBEDDED_NAME, loader_js))
    return int(m.group(1)), int(m.group(2))


def parse_mesh(blob):
    mesh = [v for n, w, v in fields(blob) if n == 1 and w == 2]
    if len(mesh) != 1:
        fail("expected one canonical_mesh (field 1), found %d" % len(mesh))
    floats, indices = [], []
    for n, w, v in fields(mesh[0]):
        if n == 1 and w == 0 and v != 0:
            fail("vertex_type %d, expected 0 (VERTEX_PT)" % v)
        if n == 2 and w == 0 and v != 0:
            fail("primitive_type %d, expected 0 (TRIANGLE)" % v)
        if n == 3:
            if w == 5:
                floats.append(struct.unpack("<f", v)[0])
            elif w == 2:
                floats.extend(struct.unpack("<%df" % (len(v) // 4), v))
            else:
                fail("vertex_buffer with wire type %d" % w)
        elif n == 4:
            if w == 0:
                indices.append(v)
            elif w == 2:
                p = 0
                while p < len(v):
                    i, p = varint(v, p)
                    indices.append(i)
            else:
                fail("index_buffer with wire type %d" % w)
    if len(floats) % 5 or len(indices) % 3:
        fail("%d floats / %d indices are not multiples of 5 / 3" % (len(floats), len(indices)))
    verts = [floats[5 * i:5 * i + 5] for i in range(len(floats) // 5)]
    tris = [indices[3 * i:3 * i + 3] for i in range(len(indices) // 3)]
    return verts, tris


def check_orientation(verts, tris):
    """Returns (consistent, z component of the summed area vector)."""
    directed = {}
    for t in tris:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0])):
            directed[(a, b)] = directed.get((a, b), 0) + 1
    consistent = all(c == 1 for c in directed.values())
    az = 0.0
    for a, b, c in tris:
        pa, pb, pc = verts[a], verts[b], verts[c]
        ux, uy = pb[0] - pa[0], pb[1] - pa[1]
        vx, vy = pc[0] - pa[0], pc[1] - pa[1]
        az += 0.5 * (ux * vy - uy * vx)
    return consistent, az


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("package_dir", help="extracted npm package (folder holding the .data and loader .js)")
    ap.add_argument("out", help="output .obj")
    ap.add_argument("--uv-js", help="uv_coords.js of @tensorflow-models/facemesh for a cross-check")
    a = ap.parse_args()

    loader = os.path.join(a.package_dir, "face_mesh_solution_packed_assets_loader.js")
    data = os.path.join(a.package_dir, "face_mesh_solution_packed_assets.data")
    start, end = embedded_range(loader)
    with open(data, "rb") as f:
        f.seek(start)
        blob = f.read(end - start)
    if len(blob) != end - start:
        fail("%s is shorter than the byte range %d..%d" % (data, start, end))
    verts, tris = parse_mesh(blob)
    if len(verts) != EXPECTED_VERTICES or len(tris) != EXPECTED_TRIANGLES:
        fail("got %d vertices / %d triangles, expected %d / %d" %
             (len(verts), len(tris), EXPECTED_VERTICES, EXPECTED_TRIANGLES))
    if any(i >= len(verts) for t in tris for i in t):
        fail("triangle index out of range")

    if a.uv_js:
        text = open(a.uv_js, encoding="utf-8").read()
        body = text[text.index("UV_COORDS"):]
        body = body[body.index("["):body.index("];") + 1]
        ref = json.loads(body)
        if len(ref) != len(verts):
            fail("uv_coords.js holds %d UVs, expected %d" % (len(ref), len(verts)))
        err = max(max(abs(v[3] - r[0]), abs(v[4] - r[1])) for v, r in zip(verts, ref))
        if err > 1e-6:
            fail("UVs differ from uv_coords.js by up to %g" % err)
        print("mediapipe_face_to_obj: UVs agree with uv_coords.js (max difference %.2g)" % err)

    consistent, az = check_orientation(verts, tris)
    if not consistent:
        fail("triangles are not consistently oriented")
    flipped = az < 0
    if flipped:
        tris = [[t[0], t[2], t[1]] for t in tris]
    # Upright, unmirrored texture: with v up, every triangle must also be counter-clockwise in
    # the UV plane (a v flip or a mirrored u would make them clockwise).
    uv_ccw = 0
    for t in tris:
        pa, pb, pc = (verts[i] for i in t)
        ua, ub, uc = (pa[3], 1 - pa[4]), (pb[3], 1 - pb[4]), (pc[3], 1 - pc[4])
        uv_ccw += (ub[0] - ua[0]) * (uc[1] - ua[1]) - (ub[1] - ua[1]) * (uc[0] - ua[0]) > 0
    if uv_ccw != len(tris):
        fail("%d of %d triangles are clockwise in UV space (v-up)" % (len(tris) - uv_ccw, len(tris)))

    tmp = a.out + ".tmp"
    with open(tmp, "w", encoding="ascii", newline="\n") as f:
        f.write("# MediaPipe canonical face mesh (468 vertices, 898 triangles)\n")
        f.write("# from npm @mediapipe/face_mesh 0.4.1657299874, %s\n" % EMBEDDED_NAME)
        f.write("# Copyright Google LLC, Apache License 2.0 (see tests/data/LICENSES.md)\n")
        f.write("# units: cm; +y up, face looks down +z; triangles counter-clockwise seen from +z\n")
        f.write("# vt: per-vertex UV with v up (OBJ convention) = (u, 1 - v_image)\n")
        f.write("# generated by scripts/tools/mediapipe_face_to_obj.py\n")
        for v in verts:
            f.write("v %.6f %.6f %.6f\n" % (v[0], v[1], v[2]))
        for v in verts:
            f.write("vt %.6f %.6f\n" % (v[3], 1.0 - v[4]))
        for t in tris:
            f.write("f %d/%d %d/%d %d/%d\n" % (t[0] + 1, t[0] + 1, t[1] + 1, t[1] + 1, t[2] + 1, t[2] + 1))
    os.replace(tmp, a.out)
    print("mediapipe_face_to_obj: wrote %s (%d vertices, %d triangles, area vector z %.1f cm^2%s)" %
          (a.out, len(verts), len(tris), abs(az), ", flipped" if flipped else ""))


if __name__ == "__main__":
    main()
