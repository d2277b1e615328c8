#!/usr/bin/python3
"""Picture of a generated mesh (qusi mesh --report): ice elements, coast elements and the
projected domain outline (GSHHG coastline or the spec's polygon) in the projection plane.

Usage: /usr/bin/python3 scripts/plot_mesh.py mesh-plot.json mesh.png [--zoom XMIN XMAX YMIN YMAX]
(coordinates in km in the projection plane)."""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402


def main(argv):
    if len(argv) not in (3, 8):
        sys.stderr.write(__doc__)
        return 2
    with open(argv[1]) as f:
        data = json.load(f)
    ice = [e["xy_km"] for e in data["elements"] if e["kind"] == "ice"]
    coast = [e["xy_km"] for e in data["elements"] if e["kind"] == "coast"]
    fig, ax = plt.subplots(figsize=(10, 10), dpi=150)
    n = len(ice) + len(coast)
    lw = 0.4 if n < 5000 else (0.2 if n < 30000 else 0.08)
    ax.add_collection(PolyCollection(ice, facecolors="#cfe8ff", edgecolors="#1f4e79",
                                     linewidths=lw))
    ax.add_collection(PolyCollection(coast, facecolors="#b5a27a", edgecolors="#5a4a2a",
                                     linewidths=lw))
    for ring in data["domain_rings_km"]:
        xs = [p[0] for p in ring] + [ring[0][0]]
        ys = [p[1] for p in ring] + [ring[0][1]]
        ax.plot(xs, ys, color="crimson", linewidth=0.6)
    ax.set_aspect("equal")
    ax.autoscale_view()
    if len(argv) == 8:
        ax.set_xlim(float(argv[4]), float(argv[5]))
        ax.set_ylim(float(argv[6]), float(argv[7]))
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    ax.set_title("%d ice and %d coast elements\n%s" % (len(ice), len(coast), data["projection"]),
                 fontsize=9)
    fig.savefig(argv[2], bbox_inches="tight")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
