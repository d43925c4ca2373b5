#!/usr/bin/env python3
"""Principal-plane plot of an `ararat render` result (brf sensor): total BRF with 2-SE bars,
single (uncollided + collided) and multiple scattering, per band; + view zenith = the sun's
side (hot spot), docs/physics.md.

    .venv/bin/python scripts/plot_brf.py RESULT.json PLOT.png
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

if len(sys.argv) != 3:
    sys.exit(__doc__)
r = json.load(open(sys.argv[1]))
sun_az = r["job"]["sun"]["azimuth_deg"] % 360.0
rows = []
for v in r["views"]:
    d = (v["azimuth_deg"] - sun_az) % 360.0
    if v["zenith_deg"] == 0:
        sign = 1.0
    elif abs(d) < 1e-6:
        sign = 1.0
    elif abs(d - 180.0) < 1e-6:
        sign = -1.0
    else:
        continue  # not in the principal plane
    rows.append((sign * v["zenith_deg"], v))
rows.sort(key=lambda t: t[0])
z = [t[0] for t in rows]
fig, ax = plt.subplots(figsize=(7.5, 4.8))
for b, nm in enumerate(r["bands_nm"]):
    tot = [t[1]["brf"][b] for t in rows]
    se = [2 * t[1]["stderr"][b] for t in rows]
    single = [t[1]["single_collided"][b] + t[1]["single_uncollided"][b] for t in rows]
    mult = [t[1]["multiple"][b] for t in rows]
    line = ax.errorbar(z, tot, yerr=se, marker="o", capsize=3, label=f"{nm:g} nm total (±2 SE)")
    c = line[0].get_color()
    ax.plot(z, single, "--", color=c, label=f"{nm:g} nm single")
    ax.plot(z, mult, ":", color=c, label=f"{nm:g} nm multiple")
ax.axvline(r["job"]["sun"]["zenith_deg"], color="grey", lw=0.8, ls="-.", label="sun (hot spot)")
ax.set_xlabel("view zenith (deg; + = sun's side)")
ax.set_ylabel("BRF")
ax.set_title(f"principal plane, sun zenith {r['job']['sun']['zenith_deg']:g}°")
ax.grid(alpha=0.3)
ax.legend(fontsize=7, ncol=2)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
print(sys.argv[2])
