#!/usr/bin/env python3
"""Writes the forest example's point cloud (examples/maps/forest.ply, binary little-endian PLY):
seeded random tree trunks (vertical cylinders) sampled on their surface every `spacing` metres,
kept off the start and goal, on a 16 x 10 m plot. Standard library only; the same seed writes the
same file. Run once before planning examples/forest_map.yaml (or examples/team_forest_map.yaml):

    python3 scripts/make_forest_map.py [--points N] [-o PATH]

--points scales the sampling (the trunks stay the same) for the scaling benchmarks (docs/maps.md).
"""
import argparse
import math
import os
import random
import struct


def trunks(seed=15, count=14, length=16.0):
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        x, y = rng.uniform(1.0, length - 1.0), rng.uniform(-5.0, 5.0)
        r = rng.uniform(0.12, 0.3)
        if math.hypot(x - 0.0, y) < 2.0 or math.hypot(x - (length - 1.0), y) < 2.0:
            continue
        if any(math.hypot(x - a, y - b) < r + c + 2.5 for a, b, c in out):
            continue  # at least 2.5 m between trunks
        out.append((x, y, r))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("-o", default=os.path.join(os.path.dirname(__file__), "..", "examples", "maps", "forest.ply"))
    ap.add_argument("--points", type=int, default=0, help="about this many points (0: spacing 0.1 m)")
    ap.add_argument("--height", type=float, default=20.0)
    a = ap.parse_args()
    ts = trunks()
    area = sum(2 * math.pi * r * a.height for _, _, r in ts)
    spacing = 0.1 if a.points <= 0 else math.sqrt(area / a.points)
    pts = []
    for x, y, r in ts:
        n_around = max(6, int(math.ceil(2 * math.pi * r / spacing)))
        n_up = max(2, int(math.ceil(a.height / spacing)))
        for k in range(n_up + 1):
            z = a.height * k / n_up
            for i in range(n_around):
                t = 2 * math.pi * i / n_around
                pts.append((x + r * math.cos(t), y + r * math.sin(t), z))
    os.makedirs(os.path.dirname(os.path.abspath(a.o)), exist_ok=True)
    tmp = a.o + ".tmp"
    with open(tmp, "wb") as f:
        f.write(b"ply\nformat binary_little_endian 1.0\ncomment slung forest example, seed 15\n")
        f.write(f"element vertex {len(pts)}\nproperty float x\nproperty float y\nproperty float z\nend_header\n".encode())
        f.write(b"".join(struct.pack("<fff", *p) for p in pts))
    os.replace(tmp, a.o)
    print(f"{a.o}: {len(pts)} points, {len(ts)} trunks, spacing {spacing:.3f} m")


if __name__ == "__main__":
    main()
