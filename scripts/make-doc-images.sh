#!/usr/bin/env bash
# The floe pictures in docs/images/ (docs/python.md shows them): sheet-wind and the Bering Strait
# wind case, each run with `qusi run`, then drawn with `qusi plot` (snapshots) and
# qusi.plot.animate (the GIFs). Run it after a build of the release preset (./qusi --help builds
# it), or with QUSI_BINARY naming another build's program; about two minutes on 2 cores. The
# Bering case needs its mesh, made here if missing (cases/bering-wind.toml says how). With
# --arch it also runs the Bering Strait arch case (below).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
qusi="${QUSI_BINARY:-$here/build/release/app/qusi}"
[[ -x "$qusi" ]] || { echo "make-doc-images: build the release preset first (./qusi --help)" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
out="$here/docs/images"
mkdir -p "$out"

"$qusi" run cases/sheet-wind.toml --quiet --out "$work/sheet-wind.h5"
if [[ ! -f build/bering-strait-elements.toml ]]; then
  "$qusi" mesh cases/mesh/bering-strait.toml --out build/bering-strait-elements.toml
fi
"$qusi" run cases/bering-wind.toml --quiet --out "$work/bering-wind.h5"

"$qusi" plot "$work/sheet-wind.h5" --out "$work/sheet-wind" --times 600 --color speed --animate none
"$qusi" plot "$work/bering-wind.h5" --out "$work/bering-wind" --times 30 --color stress \
  --shoreline h --animate none
cp "$work/sheet-wind/snapshot-600s.png" "$out/sheet-wind-speed-600s.png"
cp "$work/bering-wind/snapshot-30s.png" "$out/bering-wind-stress-30s.png"

PYTHONPATH="$here/python" QUSI_CORE_DIR="${QUSI_CORE_DIR:-$(dirname "$qusi")/../python/qusi}" \
  /usr/bin/python3 - "$work" "$out" <<'EOF'
import sys
import qusi
import qusi.plot

work, out = sys.argv[1], sys.argv[2]
with qusi.open(f"{work}/sheet-wind.h5") as run:
    qusi.plot.animate(run, out=f"{out}/sheet-wind-speed.gif", color="speed", fps=4, dpi=60)
with qusi.open(f"{work}/bering-wind.h5") as run:
    qusi.plot.animate(run, out=f"{out}/bering-wind-stress.gif", color="stress", fps=4, dpi=60,
                      shoreline="h")
EOF
ls -l "$out"

# The Bering Strait ice arch (docs/arch-diagnostics.md): four days of model time, about 25 min on
# one core, so only with --arch.
if [[ "${1:-}" == "--arch" ]]; then
  if [[ ! -f build/bering-arch-elements.toml ]]; then
    "$qusi" mesh cases/mesh/bering-arch.toml --out build/bering-arch-elements.toml
  fi
  "$qusi" run cases/bering-arch.toml --quiet --out "$work/bering-arch.h5"
  PYTHONPATH="$here/python" QUSI_CORE_DIR="${QUSI_CORE_DIR:-$(dirname "$qusi")/../python/qusi}" \
    /usr/bin/python3 - "$work" "$out" <<'EOF2'
import shutil
import sys
import qusi
import qusi.arch
import qusi.plot

work, out = sys.argv[1], sys.argv[2]
path = f"{work}/bering-arch.h5"
with qusi.open(path) as run:
    t_a = float(qusi.arch.read(run)["final"]["arch_formation_time_s"])
    qusi.plot.animate(run, out=f"{out}/bering-arch-speed.gif", color="speed", max_frames=33,
                      figsize=(4.8, 3.9), dpi=72, shoreline="i")
qusi.arch.report(path, f"{work}/arch", times=[0.0, t_a], shoreline="i", animate=False)
shutil.copy(f"{work}/arch/arch-flux.png", f"{out}/bering-arch-flux.png")
shutil.copy(f"{work}/arch/arch-position.png", f"{out}/bering-arch-position.png")
shutil.copy(f"{work}/arch/arch-speed-{t_a:g}s.png", f"{out}/bering-arch-speed-{t_a / 86400:.2f}d.png")
shutil.copy(f"{work}/arch/arch-damage-{t_a:g}s.png", f"{out}/bering-arch-damage-{t_a / 86400:.2f}d.png")
EOF2
fi
