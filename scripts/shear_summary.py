#!/usr/bin/env python3
"""Where the shear of a run went, and its late-shear state, from series.csv.

    scripts/shear_summary.py [--late-from T] RUN_DIR...

For each run: the shear strain the walls imposed by the last row (`shear_strain`) against
the shear strain of the measurement sphere's interior, the integral over shear of
2 * strain_rate_xz (eq. 3 from each output interval's displacements); then means from
T (default 5.0 s) to the end: major principal stress and strain-rate directions (degrees),
sigma_xz/zz, sigma_xx/zz, sigma_yy/zz, the top/bottom wall normal stresses, the internal
sigma_zz, the top wall's shear stress against the internal sigma_xz (kPa), and the cell's
solid fraction at shear start and late."""
import csv
import statistics as st
import sys

SHEAR_START = 3.0


def summary(run, late_from):
    rows = list(csv.DictReader(open(f"{run}/series.csv")))
    interior, prev = 0.0, None
    for r in rows:
        t = float(r["t"])
        if t < SHEAR_START:
            continue
        if prev is not None:
            interior += 2.0 * float(r["strain_rate_xz"] or 0.0) * (t - prev)
        prev = t
    late = [r for r in rows if float(r["t"]) >= late_from]
    if not late:
        return f"{run}: no rows after t = {late_from} s (last t = {rows[-1]['t']})"
    mean = lambda c: st.mean(float(r[c]) for r in late)
    start = next((r for r in rows if float(r["t"]) >= SHEAR_START - 0.005), rows[-1])
    rate_dirs = [float(r["angle_strain_rate_deg"]) for r in late if r["angle_strain_rate_deg"]]
    return (
        f"{run}: to t = {float(rows[-1]['t']):.2f} s; strain walls {float(rows[-1]['shear_strain']):.3f}, "
        f"interior {interior:.3f}; K0 {float(start['ratio_xx_zz']):.2f}; late (t >= {late_from}): "
        f"stress dir {mean('angle_stress_deg'):.1f}, strain-rate dir (median) "
        f"{st.median(rate_dirs) if rate_dirs else float('nan'):.1f}; "
        f"xz/zz {mean('ratio_xz_zz'):.3f}, xx/zz {mean('ratio_xx_zz'):.2f}, yy/zz {mean('ratio_yy_zz'):.2f}; "
        f"walls {mean('wall_sigma_top') / 1e3:.2f}/{mean('wall_sigma_bottom') / 1e3:.2f} kPa, "
        f"internal szz {mean('sigma_zz') / 1e3:.2f}; wall tau {mean('wall_tau_top') / 1e3:.2f} "
        f"vs internal sxz {mean('sigma_xz') / 1e3:.2f} kPa; cell solid fraction "
        f"{float(start['solid_fraction_cell']):.3f} -> {mean('solid_fraction_cell'):.3f}"
    )


if __name__ == "__main__":
    args = sys.argv[1:]
    late_from = 5.0
    if args[:1] == ["--late-from"]:
        late_from, args = float(args[1]), args[2:]
    if not args:
        sys.exit(__doc__)
    for run in args:
        print(summary(run, late_from))
