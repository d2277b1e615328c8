#!/usr/bin/env bash
# Mutation check of the verification suite (issue 12): applies deliberate breakages one at a
# time to a scratch copy of HEAD, rebuilds, runs the quick convergence and energy audits and the
# verification, property and cross-check tests, and tabulates which rows and tests catch each.
# A mutant nobody catches is a hole in the verification. Not part of CI (about 2-3 minutes per
# mutant on two cores).
#
#   scripts/mutants.sh [--out DIR] [--keep] [MUTANT ...]
#
#   --out DIR   where the table and each mutant's audit output go (default: mutants-out/)
#   --keep      keep the scratch worktree (default: removed at the end)
#   MUTANT      only these (default: all; --list prints them)
#
# Output: DIR/mutants.md (the table) and DIR/NAME/{convergence,energy}.json, ctest.log.
# Exit 0 when every mutant is caught, 1 when one is not, 2 on a usage or build error.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$here/mutants-out"
keep=0
only=()

# name|file|description|old text|new text (old text must occur exactly once in the file).
mutants=(
  "rk4-weight|integrators/explicit.cpp|classical RK4 weights b2, b3 = 1/3 ± 0.01 (still consistent)|{1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0}|{1.0 / 6.0, 1.0 / 3.0 + 0.01, 1.0 / 3.0 - 0.01, 1.0 / 6.0}"
  "ab3-coefficient|integrators/explicit.cpp|AB3 weights 22/12, -16/12, 6/12 (still consistent)|(23.0 / 12.0) * f_ - (16.0 / 12.0) * history_[1] + (5.0 / 12.0) * history_[0]|(22.0 / 12.0) * f_ - (16.0 / 12.0) * history_[1] + (6.0 / 12.0) * history_[0]"
  "erk-reset-once|integrators/arkode_steppers.cpp|ERKStep reset only at t = 0, not before each step (SUNDIALS 6.4 then treats c_s = 1 tables as FSAL, and steps on from its own state)|  check(module_.reset(mem, t, y_nv_.get()), \"Reset\");|  if (t == 0.0) check(module_.reset(mem, t, y_nv_.get()), \"Reset\");"
  "gyroscopic-dropped|core/model/world_dynamics.cpp|the gyroscopic torque -Ω × JΩ left out of the rigid equations|tau -= w.cross(body.inertia * w);|tau -= 0.0 * w.cross(body.inertia * w);"
  "coriolis-sign|core/model/world_dynamics.cpp|Coriolis force with the opposite sign (eq 4)|force += body.mass_kg * fcor * Vec2(v.y(), -v.x());|force += body.mass_kg * fcor * Vec2(-v.y(), v.x());"
  "friction-cap|contact/collision.cpp|friction capped at 2 λ F_elas instead of λ F_elas (eq 20-22)|spec.friction_coefficient * r.normal_force_N, r.friction);|2.0 * spec.friction_coefficient * r.normal_force_N, r.friction);"
  "transition-beta|contact/transition.cpp|the transition matches β W/2 instead of β W (eq 34)|factor * g * p.beta * in.bond_normal_energy_J|0.5 * factor * g * p.beta * in.bond_normal_energy_J"
  "collision-at-centroid|contact/collision.cpp|the elastic collision force applied at the overlap centroid, not along the chords|if (c > 0.0) r.elastic.add_pair(c * outward_q, mid, mid, b1, b2);|if (c > 0.0) { const Vec2 g = geom::area_moments(x.polygon()).centroid_m; r.elastic.add_pair(c * outward_q, g, g, b1, b2); }"
  "text-euler-coriolis-euler|integrators/text_euler.cpp|text-euler's Coriolis by forward Euler instead of AB2 (eq 44)|1.5 * f_coriolis_.segment(w0, nw) -|1.0 * f_coriolis_.segment(w0, nw) - 0.0 *"
  "dopri5-ignores-rtol|integrators/odeint_steppers.cpp|odeint-dopri5 ignores its rtol option (always 1e-10)|return std::make_unique<OdeintDopri5>(option_number(options, \"odeint-dopri5\", \"rtol\", 1e-10),|return std::make_unique<OdeintDopri5>(0.0 * option_number(options, \"odeint-dopri5\", \"rtol\", 1e-10) + 1e-10,"
  "sync-energy-noop|integrators/text_euler.cpp|text-euler's synchronised energy a no-op (Ω half a step behind q)|  return half_kick(dynamics, gyroscopic_, y, t, dt);|  return 0 * half_kick(dynamics, gyroscopic_, y, t, dt - dt);"
)

usage() { sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; }

while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$(realpath -m "$2")"; shift 2 ;;
    --keep) keep=1; shift ;;
    --list) for m in "${mutants[@]}"; do IFS='|' read -r n f d _ <<<"$m"; echo "$n  ($f) $d"; done; exit 0 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "mutants.sh: unknown option '$1' (allowed: --out DIR, --keep, --list)" >&2; exit 2 ;;
    *) only+=("$1"); shift ;;
  esac
done
for o in "${only[@]+"${only[@]}"}"; do
  found=0
  for m in "${mutants[@]}"; do [[ "${m%%|*}" == "$o" ]] && found=1; done
  if [[ $found == 0 ]]; then
    echo "mutants.sh: unknown mutant '$o' (see --list)" >&2
    exit 2
  fi
done

scratch="$(mktemp -d -t qusi-mutants.XXXXXX)"  # under $TMPDIR
cleanup() {
  if [[ $keep == 0 ]]; then
    git -C "$here" worktree remove --force "$scratch" >/dev/null 2>&1 || rm -rf "$scratch"
  else
    echo "scratch worktree kept: $scratch"
  fi
}
trap cleanup EXIT
git -C "$here" worktree add --detach "$scratch" HEAD >/dev/null
mkdir -p "$out"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
(cd "$scratch" && cmake --preset ci "${launcher[@]}" >/dev/null) || { echo "mutants.sh: configure failed" >&2; exit 2; }

build() { (cd "$scratch" && cmake --build build/ci -j2 >"$1/build.log" 2>&1); }

# One evaluation: the quick audits (every stepper) and the verification, property and
# cross-check tests (the dense-pack rows aside: a minute of runs that the others cover). Prints
# the failing rows and tests, one per line.
evaluate() {
  local dir="$1"
  local qusi="$scratch/build/ci/app/qusi"
  "$qusi" audit convergence --quick --out "$dir" >"$dir/audit.log" 2>&1 || true
  "$qusi" audit energy --quick --out "$dir" >>"$dir/audit.log" 2>&1 || true
  (cd "$scratch" && ctest --preset ci -L 'verification|property|crosscheck' -E DensePack -j2 \
      --timeout 600 \
      >"$dir/ctest.log" 2>&1) || true
  /usr/bin/python3 - "$dir" <<'PY'
import json, os, re, sys
d = sys.argv[1]
for name in ("convergence", "energy"):
    path = os.path.join(d, name + ".json")
    if not os.path.exists(path):
        print(f"{name} audit: no output (crashed)")
        continue
    for r in json.load(open(path)):
        if not r["pass"]:
            print(f"{name}: {r['case']} {r['integrator']} ({r['kind']})")
for line in open(os.path.join(d, "ctest.log")):
    # Parametrised tests carry "  # GetParam() = ..." between the name and the status.
    m = re.match(r"\s*\d+ - (\S+).*\((Failed|Timeout|SEGFAULT|Subprocess aborted|Child aborted|Exception)\)", line)
    if m:
        print(f"test: {m.group(1)}")
PY
}

echo "baseline: building and evaluating HEAD"
mkdir -p "$out/baseline"
build "$out/baseline" || { echo "mutants.sh: baseline build failed ($out/baseline/build.log)" >&2; exit 2; }
evaluate "$out/baseline" >"$out/baseline/caught.txt"
if [[ -s "$out/baseline/caught.txt" ]]; then
  echo "mutants.sh: HEAD itself fails rows or tests; fix those first:" >&2
  cat "$out/baseline/caught.txt" >&2
  exit 2
fi

table="$out/mutants.md"
{
  echo "# Mutation check ($(git -C "$here" rev-parse --short HEAD))"
  echo
  echo "Each mutant alone, rebuilt; caught by the quick convergence and energy audits (every stepper)"
  echo "and the verification, property and cross-check tests (scripts/mutants.sh)."
  echo
  echo "| mutant | file | breakage | caught by | examples |"
  echo "|---|---|---|---|---|"
} >"$table"
missed=0
for m in "${mutants[@]}"; do
  IFS='|' read -r name file desc old new <<<"$m"
  if [[ ${#only[@]} -gt 0 ]] && [[ ! " ${only[*]} " == *" $name "* ]]; then continue; fi
  echo "mutant $name: $desc"
  dir="$out/$name"
  mkdir -p "$dir"
  OLD="$old" NEW="$new" FILE="$scratch/$file" /usr/bin/python3 - <<'PY' || { echo "mutants.sh: $name: the text to replace is not in $file exactly once" >&2; exit 2; }
import os, sys
p, old, new = os.environ["FILE"], os.environ["OLD"], os.environ["NEW"]
s = open(p).read()
if s.count(old) != 1:
    sys.exit(1)
open(p, "w").write(s.replace(old, new))
PY
  if build "$dir"; then
    evaluate "$dir" >"$dir/caught.txt"
    n=$(wc -l <"$dir/caught.txt")
    audits=$(grep -c -E '^(convergence|energy)' "$dir/caught.txt" || true)
    tests=$(grep -c '^test:' "$dir/caught.txt" || true)
    examples=$(head -n 4 "$dir/caught.txt" | sed 's/|/\\|/g' | paste -sd ';' - | sed 's/;/; /g')
    caught="$audits audit rows, $tests tests"
  else
    n=1
    caught="does not build"
    examples="see $name/build.log"
  fi
  [[ $n -eq 0 ]] && { caught="**not caught**"; missed=$((missed + 1)); }
  echo "| $name | $file | $desc | $caught | $examples |" >>"$table"
  git -C "$scratch" checkout -- "$file"
done
echo "mutation table: $table"
cat "$table"
[[ $missed -eq 0 ]]
