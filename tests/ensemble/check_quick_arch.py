#!/usr/bin/python3
"""The quick tier of the Bering Strait arch (cases/ensembles/bering-arch-quick.toml), run by
ctest under `mpirun -n 2`: both members (mesh seeds 1 and 2, 2 h each) ran on different ranks,
succeeded, and their diagnostics say what the first hours of the case are (ice flows south
through the narrows, bonds fail at the strait); each member's run file holds its
/diagnostics/arch group with the same numbers as the summary. Usage: check_quick_arch.py DIR."""

import json
import math
import os
import sys

import h5py


def fail(msg):
    sys.stderr.write(f"check_quick_arch: {msg}\n")
    sys.exit(1)


def main(out):
    with open(os.path.join(out, "ensemble.json")) as f:
        summary = json.load(f)
    rows = summary["rows"]
    if len(rows) != 2:
        fail(f"{len(rows)} members, expected 2")
    if sorted(r["rank"] for r in rows) != [0, 1]:
        fail(f"members ran on ranks {[r['rank'] for r in rows]}, expected one on each of 0 and 1")
    if [r["seed"] for r in rows] != [1, 2]:
        fail(f"seeds {[r['seed'] for r in rows]}, expected [1, 2]")
    for r in rows:
        if r["exit_status"] != 0:
            fail(f"member {r['index']} failed ({r['exit_status']}): {r['error']}")
        d = r["diagnostics"]
        # In 2 h the broken ice near the narrows crosses them: hundreds of km2 (seed 1: about
        # 60 km2 an hour at the start, one 4 km floe is 14-50 km2), so more than one floe's worth.
        if not d["total_area_m2"] > 50e6:
            fail(f"member {r['index']}: net area through the narrows {d['total_area_m2']} m2, "
                 "expected more than one floe (50 km2)")
        # The pack breaks at the strait's corners: 16 % of the bonds within the first hour
        # (seed 1), far below the 90 % of a pack that shatters everywhere.
        if not 0.02 < d["failed_bond_fraction"] < 0.9:
            fail(f"member {r['index']}: failed bond fraction {d['failed_bond_fraction']}")
        with h5py.File(os.path.join(out, r["output"]), "r") as f:
            g = f["diagnostics/arch"]
            for k in ("total_area_m2", "failed_bond_fraction"):
                if not math.isclose(float(g.attrs[k]), d[k], rel_tol=0, abs_tol=0):
                    fail(f"member {r['index']}: {k} {g.attrs[k]} in the file, {d[k]} in the summary")
            if g["cumulative_area_m2"][-1] != d["total_area_m2"]:
                fail(f"member {r['index']}: the flux series does not end at the total")
    print(f"check_quick_arch: 2 members on ranks 0 and 1: "
          + ", ".join(f"seed {r['seed']}: {r['diagnostics']['total_area_m2'] / 1e6:.0f} km2 through, "
                      f"{100 * r['diagnostics']['failed_bond_fraction']:.1f} % bonds failed"
                      for r in rows))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        fail("usage: check_quick_arch.py DIR")
    main(sys.argv[1])
