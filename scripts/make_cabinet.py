#!/usr/bin/python3
"""Writes data/objects/cabinet.ply: the shipped example object of the
whole-system chain (issue 12), a loudspeaker-cabinet-like closed surface.

Shape (metres, object frame: origin on the turntable axis at the centre of
the bottom face, z up, bottom face at z = 0):
  - a rounded rectangle W x D (x, y) with vertical edges of radius R,
    extruded from z = 0 to z = H - C;
  - a 45-degree bevel of width C around the top: the outline offset inwards
    by t at z = H - C + t, up to the top face at z = H.
Triangles are counter-clockwise seen from outside (outward normals); every
edge is shared by exactly two triangles (closed). The surface is a stack of
rings with the same number of points (the outline: straight sides every
about STEP, each corner arc in ARC segments) from the bottom centre, out
over the bottom face, up the sides and the bevel, in over the top to its
centre.

Exact enclosed volume (inscribed arcs, n = 4 ARC sides per full circle,
A(t) the polygon area of the outline offset by t):
  A(t) = 4 (W/2 - t)(D/2 - t) - (r - t)^2 (4 - (n/2) sin(2 pi / n))
  V = (H - C) A(0) + integral_0^C A(t) dt
(tests/pipelines/test_turntable_object.cpp checks it, and the smooth value
with pi in place of (n/2) sin(2 pi / n)).

Usage: /usr/bin/python3 scripts/make_cabinet.py [OUTPUT]
"""
import math
import sys

import numpy as np

W, D, H = 0.18, 0.15, 0.25  # width (x), depth (y), height (z)
R = 0.02  # vertical edge radius
C = 0.01  # top bevel width (45 degrees)
STEP = 0.0125  # target spacing of the rings and of the outline's straight parts
ARC = 8  # segments per corner arc
CAP_RINGS = 5  # rings on the bottom and on the top face (besides the outline)


def outline():
    """(q, n) pairs, counter-clockwise seen from +z: the outline offset by t is q + (R - t) n."""
    ax, ay = W / 2 - R, D / 2 - R
    corners = [(ax, ay), (-ax, ay), (-ax, -ay), (ax, -ay)]
    # straight side before each corner: from the previous corner's end to this corner's start
    sides = [((ax, -ay), (ax, ay), (1, 0)), ((ax, ay), (-ax, ay), (0, 1)), ((-ax, ay), (-ax, -ay), (-1, 0)),
             ((-ax, -ay), (ax, -ay), (0, -1))]
    pts = []
    for i in range(4):
        (x0, y0), (x1, y1), n = sides[i]
        segs = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / STEP))
        for s in range(segs):
            f = s / segs
            pts.append(((x0 + f * (x1 - x0), y0 + f * (y1 - y0)), n))
        cx, cy = corners[i]
        for s in range(ARC):
            phi = (i + s / ARC) * math.pi / 2
            pts.append(((cx, cy), (math.cos(phi), math.sin(phi))))
    q = np.array([p[0] for p in pts], dtype=float)
    n = np.array([p[1] for p in pts], dtype=float)
    return q, n


def rings():
    q, n = outline()
    ring = lambda t, z, scale=1.0: np.column_stack([scale * (q + (R - t) * n), np.full(len(q), z)])
    out = []
    for j in range(1, CAP_RINGS + 1):  # bottom face, from the centre outwards
        out.append(ring(0.0, 0.0, j / CAP_RINGS))
    levels = max(1, math.ceil((H - C) / STEP))
    for j in range(1, levels + 1):  # the sides
        out.append(ring(0.0, j * (H - C) / levels))
    for j in range(CAP_RINGS, 0, -1):  # top face (after the bevel), from the outline inwards
        out.append(ring(C, H, j / CAP_RINGS))
    return out


def build():
    rs = rings()
    m = len(rs[0])
    vertices = [np.array([[0.0, 0.0, 0.0]])] + rs + [np.array([[0.0, 0.0, H]])]
    offsets = np.cumsum([0] + [len(v) for v in vertices])
    tris = []
    first = offsets[1]
    for k in range(m):  # bottom centre fan
        tris.append((0, first + (k + 1) % m, first + k))
    for r in range(len(rs) - 1):
        a, b = offsets[1 + r], offsets[2 + r]
        for k in range(m):
            k1 = (k + 1) % m
            tris.append((a + k, a + k1, b + k1))
            tris.append((a + k, b + k1, b + k))
    last, top = offsets[len(rs)], offsets[len(rs) + 1]
    for k in range(m):  # top centre fan
        tris.append((last + k, last + (k + 1) % m, top))
    return np.vstack(vertices), np.array(tris, dtype=np.int64)


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "data/objects/cabinet.ply"
    v, t = build()
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\n")
        f.write("comment metrobot example object: loudspeaker-like cabinet, scripts/make_cabinet.py\n")
        f.write(f"comment W {W} D {D} H {H} R {R} C {C} STEP {STEP} ARC {ARC} CAP_RINGS {CAP_RINGS} (m)\n")
        f.write(f"element vertex {len(v)}\nproperty double x\nproperty double y\nproperty double z\n")
        f.write(f"element face {len(t)}\nproperty list uchar int vertex_indices\nend_header\n")
        for p in v:
            f.write(f"{p[0]:.10g} {p[1]:.10g} {p[2]:.10g}\n")
        for tri in t:
            f.write(f"3 {tri[0]} {tri[1]} {tri[2]}\n")
    print(f"{path}: {len(v)} vertices, {len(t)} triangles")


if __name__ == "__main__":
    main()
