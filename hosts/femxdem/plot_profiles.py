#!/usr/bin/env python3
"""plot_profiles.py: the femxdem column's profiles over time as an SVG (standard library only).

    python3 hosts/femxdem/plot_profiles.py RUN.csv OUT.svg

RUN.csv is the stdout of femxdem or femxdem_f. Three panels against the height z (m), one
line per macro increment (light: early, dark: late): the element shear stress sym sigma_xz
(Pa, compression positive, so simple shear with du_x/dz > 0 makes it negative), the element
shear strain accumulated since the preparation, and the nodal velocity v_x (m/s) of the
increment (its displacement over its duration).
"""
import math
import sys


def read(path):
    """Element stresses/strains and node velocities per increment, from a femxdem CSV."""
    elem, node = {}, {}
    for line in open(path):
        f = line.strip().split(",")
        if f[0] == "elem":
            k, z = int(f[1]), float(f[3])
            tau = 0.5 * (float(f[8]) + float(f[12]))
            elem.setdefault(k, []).append((z, tau))
        elif f[0] == "node":
            k, z, ux, vx = int(f[1]), float(f[3]), float(f[4]), float(f[6])
            node.setdefault(k, []).append((z, ux, vx))
    gamma = {}
    for k, nodes in node.items():
        gamma[k] = [
            (0.5 * (a[0] + b[0]), (b[1] - a[1]) / (b[0] - a[0])) for a, b in zip(nodes, nodes[1:])
        ]
    velocity = {k: [(z, vx) for z, _, vx in v] for k, v in node.items() if k > 0}
    return elem, gamma, velocity


def colour(t):
    """From light blue (t = 0) to dark blue (t = 1)."""
    r, g, b = (int(200 - 190 * t), int(220 - 170 * t), int(255 - 115 * t))
    return f"#{r:02x}{g:02x}{b:02x}"


def ticks(lo, hi, count=4):
    """About `count` round tick values (1, 2 or 5 times a power of ten apart) in [lo, hi]."""
    raw = (hi - lo) / count if hi > lo else 1.0
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(b * power for b in (1, 2, 5, 10) if b * power >= raw)
    out, v = [], math.ceil(lo / step) * step
    while v <= hi + 1e-9 * step:
        out.append(0.0 if abs(v) < 1e-9 * step else v)
        v += step
    return out


def panel(x0, y0, w, h, zmax, series, title, xlabel, out):
    """One panel: `series` maps increment -> [(z, value)], drawn as value (x) against z (y)."""
    values = [v for pts in series.values() for _, v in pts]
    lo, hi = min(values), max(values)
    if hi == lo:
        lo, hi = lo - 1, hi + 1
    pad = 0.05 * (hi - lo)
    lo, hi = lo - pad, hi + pad

    def px(v):
        return x0 + (v - lo) / (hi - lo) * w

    def py(z):
        return y0 + h - z / zmax * h

    out.append(f'<rect x="{x0}" y="{y0}" width="{w}" height="{h}" fill="none" stroke="#444"/>')
    out.append(f'<text x="{x0 + w / 2}" y="{y0 - 8}" text-anchor="middle">{title}</text>')
    out.append(
        f'<text x="{x0 + w / 2}" y="{y0 + h + 36}" text-anchor="middle">{xlabel}</text>'
    )
    for v in ticks(lo, hi):
        out.append(f'<line x1="{px(v):.1f}" y1="{y0 + h}" x2="{px(v):.1f}" y2="{y0 + h + 4}" '
                   'stroke="#444"/>')
        out.append(f'<text x="{px(v):.1f}" y="{y0 + h + 17}" text-anchor="middle" '
                   f'font-size="10">{v:.3g}</text>')
    for z in ticks(0.0, zmax):
        out.append(f'<line x1="{x0 - 4}" y1="{py(z):.1f}" x2="{x0}" y2="{py(z):.1f}" '
                   'stroke="#444"/>')
        out.append(f'<text x="{x0 - 6}" y="{py(z) + 3:.1f}" text-anchor="end" '
                   f'font-size="10">{z:.3g}</text>')
    keys = sorted(series)
    for i, k in enumerate(keys):
        t = i / max(len(keys) - 1, 1)
        pts = " ".join(f"{px(v):.1f},{py(z):.1f}" for z, v in series[k])
        out.append(f'<polyline points="{pts}" fill="none" stroke="{colour(t)}" '
                   'stroke-width="1.5"/>')
        for z, v in series[k]:
            out.append(f'<circle cx="{px(v):.1f}" cy="{py(z):.1f}" r="2" fill="{colour(t)}"/>')


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_profiles.py RUN.csv OUT.svg")
    elem, gamma, velocity = read(sys.argv[1])
    last = max(elem)
    w, h, gap, left, top = 230, 300, 80, 70, 50
    width = left + 3 * w + 2 * gap + 20
    height = top + h + 90
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'font-family="sans-serif" font-size="12">',
        f'<rect width="{width}" height="{height}" fill="white"/>',
        f'<text x="{left - 50}" y="{top + h / 2}" transform="rotate(-90 {left - 50} '
        f'{top + h / 2})" text-anchor="middle">z (m)</text>',
    ]
    zmax = max(z for pts in velocity.values() for z, _ in pts)
    panel(left, top, w, h, zmax, elem, "shear stress per element", "sym σ_xz (Pa)", out)
    panel(left + w + gap, top, w, h, zmax, gamma, "shear strain since preparation", "γ_xz = du_x/dz",
          out)
    panel(left + 2 * (w + gap), top, w, h, zmax, velocity, "velocity per increment", "v_x (m/s)", out)
    out.append(f'<text x="{left}" y="{top + h + 70}" font-size="11">Lines: increments 0 '
               f'(light) to {last} (dark); σ compression positive.</text>')
    out.append("</svg>")
    with open(sys.argv[2], "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
