#!/usr/bin/env bash
# End-to-end speed and memory of `qusi run` on hexagon sheets (issue 14's table): bonded and
# unbonded (every neighbour a collision candidate) sheets of 1e3, 1e4, 1e5 (and with --large
# 1e6) elements under a 15 m/s wind, text-euler at dt 0.25 s with an energy row every 4 steps and
# one frame at the end, at 1 and 2 threads. Prints one markdown table: the run's own stepping
# time (the summary's wall time: steps, energy rows and output, not the construction) per
# element-step (both frames included), the speed-up over one thread, the whole process's wall time, and the peak
# resident memory. It measures; it asserts nothing. Run from the repository root after building
# the release preset:
#   cmake --preset release && cmake --build build/release --target qusi
#   scripts/bench-run.sh [--large] [--threads "1 2"]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
qusi="${QUSI:-$here/build/release/app/qusi}"
sides=(32 100 316)
threads=(1 2)
while [[ $# -gt 0 ]]; do
  case "$1" in
    --large) sides+=(1000); shift ;;
    --threads) read -r -a threads <<<"$2"; shift 2 ;;
    *) echo "bench-run.sh: unknown argument '$1'; allowed: --large, --threads \"N ...\"" >&2; exit 2 ;;
  esac
done
[[ -x "$qusi" ]] || { echo "bench-run.sh: $qusi is not built (cmake --build build/release --target qusi)" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# Steps per size: about 1e7 element-steps per run (at least 20 steps), so that stepping, not the
# two full frames (t = 0 and the end), dominates the run's time.
steps_for() { local n=$(($1 * $1)); local s=$((10000000 / n)); ((s < 20)) && s=20; echo "$s"; }

case_file() {  # case_file SIDE BONDED STEPS -> path
  local side="$1" bonded="$2" steps="$3"
  local f="$work/sheet-$side-$bonded.toml"
  local t_end
  t_end=$(awk "BEGIN{print $steps * 0.25}")
  cat >"$f" <<EOF
[case]
name = "bench-sheet"
[time]
dt_s = 0.25
t_end_s = $t_end
integrator = "text-euler"
[output]
interval_s = $t_end
energy_interval_s = 1.0
[elements]
source = "lattice"
[elements.lattice]
rows = $side
cols = $side
side_m = 1000.0
centre_lon_deg = -170.0
centre_lat_deg = 72.0
perturbation = 0.1
seed = 7
[forcing.wind]
kind = "uniform"
east = 15.0
north = 0.0
EOF
  if [[ "$bonded" == 0 ]]; then
    printf '[[elements.set]]\ngroup = 0\nbond = false\n' >>"$f"
  fi
  echo "$f"
}

echo "| elements | sheet | threads | steps | ns/element-step | speed-up | process wall s | peak RSS MB |"
echo "|---|---|---|---|---|---|---|---|"
for side in "${sides[@]}"; do
  for bonded in 1 0; do
    steps=$(steps_for "$side")
    f=$(case_file "$side" "$bonded" "$steps")
    base=""
    for th in "${threads[@]}"; do
      out="$work/out-$side-$bonded-$th.h5"
      /usr/bin/time -f '%e %M' -o "$work/time.txt" \
        "$qusi" run "$f" --out "$out" --threads "$th" >"$work/stdout.txt"
      # "case bench-sheet: S steps to t = T s with text-euler in W s (...)"
      wall=$(sed -n 's/.* in \([0-9.e+-]*\) s (.*/\1/p' "$work/stdout.txt" | head -1)
      read -r proc_wall rss_kb <"$work/time.txt"
      ns=$(awk "BEGIN{printf \"%.0f\", 1e9 * $wall / ($steps * $side * $side)}")
      [[ -z "$base" ]] && base="$ns"
      speedup=$(awk "BEGIN{printf \"%.2f\", $base / $ns}")
      kind=$([[ "$bonded" == 1 ]] && echo bonded || echo unbonded)
      echo "| $((side * side)) | $kind | $th | $steps | $ns | $speedup | $proc_wall | $((rss_kb / 1024)) |"
      rm -f "$out"
    done
  done
done
