#!/usr/bin/env python3
"""Compare two EPVH hulls written by epvh_bench (EPVH_BENCH_DUMP=prefix).

Exactness check for speed work: the same polyhedron has the same vertex set
(each vertex is a point named by three cone faces) and the same volume; the
triangulation of its planar faces may differ. Prints the vertex counts, the
largest distance from a vertex of one hull to the nearest vertex of the other
(relative to the hull's size) and the volumes. Exit 0 when the vertex sets
match within --tol (relative) and the volumes within --vol-tol.
Run: compare_off.py before.off after.off [--tol 1e-9] [--vol-tol 1e-9]
"""
import argparse
import sys


def read_off(path):
    with open(path) as f:
        tokens = f.read().split()
    assert tokens[0] == "OFF"
    nv, nf = int(tokens[1]), int(tokens[2])
    pos = []
    k = 4
    for _ in range(nv):
        pos.append((float(tokens[k]), float(tokens[k + 1]), float(tokens[k + 2])))
        k += 3
    faces = []
    for _ in range(nf):
        n = int(tokens[k])
        faces.append(tuple(int(t) for t in tokens[k + 1:k + 1 + n]))
        k += 1 + n
    return pos, faces


def volume(pos, faces):
    v = 0.0
    for a, b, c in faces:
        ax, ay, az = pos[a]
        bx, by, bz = pos[b]
        cx, cy, cz = pos[c]
        v += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return v / 6.0


def max_nearest(a, b, cell):
    """Largest distance from a point of a to its nearest point of b (grid hash)."""
    grid = {}
    for p in b:
        grid.setdefault(tuple(int(x // cell) for x in p), []).append(p)
    worst = 0.0
    for p in a:
        key = tuple(int(x // cell) for x in p)
        best = float("inf")
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for q in grid.get((key[0] + dx, key[1] + dy, key[2] + dz), ()):
                        d = sum((p[i] - q[i]) ** 2 for i in range(3))
                        best = min(best, d)
        worst = max(worst, best ** 0.5 if best < float("inf") else float("inf"))
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--vol-tol", type=float, default=1e-9)
    args = ap.parse_args()
    pa, fa = read_off(args.before)
    pb, fb = read_off(args.after)
    lo = [min(p[i] for p in pa) for i in range(3)]
    hi = [max(p[i] for p in pa) for i in range(3)]
    size = max(hi[i] - lo[i] for i in range(3))
    cell = size * 1e-3
    d_ab = max_nearest(pa, pb, cell) / size
    d_ba = max_nearest(pb, pa, cell) / size
    va, vb = volume(pa, fa), volume(pb, fb)
    exact = sum(1 for _ in set(pa) & set(pb))
    print(f"vertices {len(pa)} vs {len(pb)} (bitwise equal {exact}), triangles {len(fa)} vs {len(fb)}")
    print(f"max vertex distance (relative to size {size:.6g}): before->after {d_ab:.3g}, after->before {d_ba:.3g}")
    print(f"volume {va:.17g} vs {vb:.17g} (relative difference {abs(va - vb) / abs(va):.3g})")
    ok = len(pa) == len(pb) and d_ab <= args.tol and d_ba <= args.tol and abs(va - vb) <= args.vol_tol * abs(va)
    print("SAME polyhedron" if ok else "DIFFERENT")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
