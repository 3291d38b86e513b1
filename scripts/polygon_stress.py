#!/usr/bin/env python3
"""Writes an OFF file of FACES polygon faces, each listing all N vertices (rotated by one per
face), for timing `srwave info FILE --triangulate` (docs/mesh_io.md, "Polygon faces"):
  spiral  N points spiralling over a unit sphere (far from planar; no triangulation exists in
          CGAL's Delaunay search spaces)
  random  N random points in a cube (far from planar, self-intersecting)
  star    N points on a wavy planar star (not convex)
Usage: scripts/polygon_stress.py spiral|random|star N FACES OUT.off
  e.g. scripts/polygon_stress.py random 256 256 x.off &&
       /usr/bin/time -f '%e s %M KB' build/srwave info x.off --triangulate"""
import math
import random
import sys

kind, n, faces, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
rng = random.Random(1)
points = []
for k in range(n):
    if kind == "spiral":
        z = -1 + 2 * (k + 0.5) / n
        r, t = math.sqrt(1 - z * z), 2.399963 * k
        points.append((r * math.cos(t), r * math.sin(t), z))
    elif kind == "random":
        points.append(tuple(rng.uniform(-1, 1) for _ in range(3)))
    elif kind == "star":
        r, a = 1 + 0.3 * (k % 2), 2 * math.pi * k / n
        points.append((r * math.cos(a), r * math.sin(a), 0.0))
    else:
        sys.exit(f"unknown kind {kind!r}: spiral, random or star")
with open(out, "w") as f:
    f.write(f"OFF\n{n} {faces} 0\n")
    for p in points:
        f.write("%r %r %r\n" % p)
    for s in range(faces):
        f.write(str(n) + "".join(f" {(k + s) % n}" for k in range(n)) + "\n")
