#!/usr/bin/env python3
"""Widest horizontal route through a team scene of vertical cylinders (docs/team_benchmark.md).

For each scenario file (slung-scenario/1 text as written by `slung_team_scenes --failures DIR`:
cylinders and world bounds on one line each), the route from the start load position to the goal
that keeps the largest distance from every cylinder surface and the world's side walls, on a
2 cm grid (a maximin path, Dijkstra on the bottleneck). Prints the bottleneck as a gap width
(twice the clearance): the narrowest opening the team has to pass on the best route.

    scripts/widest_route.py /tmp/failures/*.yaml
"""
import heapq
import math
import re
import sys


def parse(path):
    text = open(path).read()
    num = r"([-\d.eE+]+)"
    cyl = [tuple(map(float, m)) for m in re.findall(r"center: \[" + num + r", " + num + r"\], radius: " + num, text)]
    start = [float(x) for x in re.search(r"start: \{load_position: \[([^\]]+)\]", text).group(1).split(",")]
    goal = [float(x) for x in re.search(r"goal: \{load_position: \[([^\]]+)\]", text).group(1).split(",")]
    b = re.search(r"bounds: \[\[([^\]]+)\], \[([^\]]+)\]\]", text)
    lo = [float(x) for x in b.group(1).split(",")]
    hi = [float(x) for x in b.group(2).split(",")]
    count = re.search(r"count: (\d+)", text)
    return cyl, start, goal, lo, hi, int(count.group(1)) if count else 0


def widest_gap(path, h=0.02):
    cyl, start, goal, lo, hi, n = parse(path)
    nx, ny = int((hi[0] - lo[0]) / h), int((hi[1] - lo[1]) / h)
    clear = [[0.0] * ny for _ in range(nx)]
    for i in range(nx):
        x = lo[0] + (i + 0.5) * h
        for j in range(ny):
            y = lo[1] + (j + 0.5) * h
            c = min(y - lo[1], hi[1] - y)
            for cx, cy, r in cyl:
                c = min(c, math.hypot(x - cx, y - cy) - r)
            clear[i][j] = c
    cell = lambda p: (min(nx - 1, int((p[0] - lo[0]) / h)), min(ny - 1, int((p[1] - lo[1]) / h)))
    (si, sj), goal_cell = cell(start), cell(goal)
    best = [[-math.inf] * ny for _ in range(nx)]
    best[si][sj] = clear[si][sj]
    queue = [(-best[si][sj], si, sj)]
    while queue:
        v, i, j = heapq.heappop(queue)
        v = -v
        if v < best[i][j]:
            continue
        if (i, j) == goal_cell:
            return 2.0 * v, n
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < nx and 0 <= b < ny:
                w = min(v, clear[a][b])
                if w > best[a][b]:
                    best[a][b] = w
                    heapq.heappush(queue, (-w, a, b))
    return 0.0, n


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for f in sys.argv[1:]:
        gap, n = widest_gap(f)
        print(f"{f}: {n} vehicles, widest route's narrowest gap {gap:.3f} m")
