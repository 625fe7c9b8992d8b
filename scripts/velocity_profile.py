#!/usr/bin/env python3
"""Velocity profile across the gap from a run's VTK snapshot: the mean v_x of the particles
(spheres and polyhedra) in each of NBINS layers of the gap, against the profile the walls
impose (top wall -x, bottom wall +x, each at shear_rate * gap / 2).

    scripts/velocity_profile.py RUN_DIR/vtk INDEX [NBINS=10] [SHEAR_RATE=0.1]

INDEX is the snapshot number (spheres_INDEX.vtp, polyhedra_INDEX.vtp, walls_INDEX.vtp).
A dense sample between flat walls slips: the layers next to the walls lag them and the
interior moves almost as one block (docs/reproduction.md, "Where the shear goes")."""
import re, sys, glob, math

def arrays(path):
    """DataArrays by name; a repeated name (the Polys' connectivity after the Verts') gets a '2'."""
    txt = open(path).read()
    out = {}
    for m in re.finditer(r'<DataArray[^>]*Name="([A-Za-z_]+)"[^>]*>(.*?)</DataArray>', txt, re.S):
        name, body = m.group(1), m.group(2)
        while name in out:
            name += '2'
        out[name] = [float(x) for x in body.split()]
    return out

def load(snapdir, index):
    pts, vel = [], []
    for kind in ('spheres', 'polyhedra'):
        f = f'{snapdir}/{kind}_{index:04d}.vtp'
        try:
            a = arrays(f)
        except FileNotFoundError:
            continue
        p, v = a.get('Points', []), a.get('velocity', [])
        # polyhedra files hold vertices as Points; their centres are in a 'center' array if present
        if kind == 'polyhedra':
            # one cell per face, tagged with the particle id; the centre is the mean of the
            # particle's vertices (the centroid, for a regular polyhedron)
            conn, offs, ids = a['connectivity2'], a['offsets2'], a['id']
            verts, pv = {}, {}
            start = 0
            for c, end in enumerate(offs):
                pid = int(ids[c])
                verts.setdefault(pid, set()).update(int(x) for x in conn[start:int(end)])
                pv[pid] = v[3*c:3*c+3]
                start = int(end)
            P = a['Points']
            for pid, vs in verts.items():
                cx = [sum(P[3*j+k] for j in vs) / len(vs) for k in range(3)]
                pts.append(cx); vel.append(pv[pid])
            continue
        n = min(len(p), len(v)) // 3
        for i in range(n):
            pts.append(p[3*i:3*i+3]); vel.append(v[3*i:3*i+3])
    return pts, vel

def walls(snapdir, index):
    a = arrays(f'{snapdir}/walls_{index:04d}.vtp')
    z = a['Points'][2::3]
    return min(z), max(z)

if __name__ == '__main__':
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    snapdir, index = sys.argv[1], int(sys.argv[2])
    nbins = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    pts, vel = load(snapdir, index)
    zb, zt = walls(snapdir, index)
    gamma = float(sys.argv[4]) if len(sys.argv) > 4 else 0.1
    h = zt - zb
    print(f'# {len(pts)} particles, gap {h*100:.2f} cm; walls +-{gamma*h/2*1000:.2f} mm/s')
    print('# z/H   mean vx (mm/s)   imposed (mm/s)   n')
    bins = [[0.0, 0] for _ in range(nbins)]
    for p, v in zip(pts, vel):
        k = min(nbins - 1, max(0, int((p[2] - zb) / h * nbins)))
        bins[k][0] += v[0]; bins[k][1] += 1
    for k, (s, n) in enumerate(bins):
        zc = (k + 0.5) / nbins
        imposed = gamma * h * (0.5 - zc)  # top wall -x, bottom +x
        print(f'{zc:5.2f}  {s / max(n,1) * 1000:10.3f}  {imposed * 1000:10.3f}  {n}')
