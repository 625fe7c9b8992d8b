#!/usr/bin/env python3
# SPDX-License-Identifier: MIT OR Apache-2.0
"""Compare two LAMMPS per-atom dumps (id fx fy fz tqx tqy tqz, sorted by id, same frames).

usage: compare.py A.dump B.dump TOLERANCE [COLUMN_A [COLUMN_B]]
The six compared columns start at COLUMN_A (default 1, after the id) in A and COLUMN_B
(default COLUMN_A) in B: fx fy fz tqx tqy tqz. For every frame and atom, the difference of the force (and of the torque) is divided by the
frame's largest force (torque) magnitude; the largest such ratio over all frames is printed
and must not exceed TOLERANCE (exit 1 otherwise). Frames, atom ids and counts must agree."""
import math
import sys


def frames(path, first):
    out, lines = [], open(path).read().split("\n")
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            start = next(i for i in range(k, len(lines)) if lines[i].startswith("ITEM: ATOMS")) + 1
            rows = [lines[i].split() for i in range(start, start + n)]
            out.append((step, [(int(r[0]), [float(v) for v in r[first:first + 6]]) for r in rows]))
            k = start + n
        else:
            k += 1
    return out


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def main():
    first_a = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    first_b = int(sys.argv[5]) if len(sys.argv) > 5 else first_a
    a, b, tol = frames(sys.argv[1], first_a), frames(sys.argv[2], first_b), float(sys.argv[3])
    if [s for s, _ in a] != [s for s, _ in b] or not a:
        sys.exit(f"the dumps have different (or no) frames: {[s for s, _ in a]} vs {[s for s, _ in b]}")
    worst = (0.0, None)
    for (step, ra), (_, rb) in zip(a, b):
        if [i for i, _ in ra] != [i for i, _ in rb]:
            sys.exit(f"step {step}: the atom ids differ")
        for part, what in ((slice(0, 3), "force"), (slice(3, 6), "torque")):
            scale = max(norm(v[part]) for _, v in rb) or 1.0
            for (i, va), (_, vb) in zip(ra, rb):
                d = norm([x - y for x, y in zip(va[part], vb[part])]) / scale
                if d > worst[0]:
                    worst = (d, f"step {step}, atom {i}, {what}")
    frames_n, atoms = len(a), len(a[0][1])
    print(f"compared {frames_n} frames x {atoms} atoms: largest difference {worst[0]:.3e} "
          f"of the frame's largest magnitude ({worst[1] or 'none'}); tolerance {tol:g}")
    sys.exit(0 if worst[0] <= tol else 1)


main()
