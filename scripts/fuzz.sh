#!/usr/bin/env bash
# Fuzz the input readers with libFuzzer (docs/fuzzing.md).
#
#   scripts/fuzz.sh [SECONDS_PER_HARNESS]     (default 30)
#
# Installs clang 14 and its fuzzer runtime if missing (apt-get; root or sudo), configures and
# builds the fuzz preset (build/fuzz), then runs each harness in turn for SECONDS on a scratch
# copy of its seed corpus (tests/fuzz/corpus/<harness>), so the checked-in seeds never grow.
# A hang (one input running over 10 s), a crash, a sanitizer report, a leak, an input needing
# more than 2048 MB or an unexpected exception makes the harness fail; the script runs every
# harness and exits 1 if any failed. Failing inputs are kept in build/fuzz/artifacts/, logs in
# build/fuzz/logs/.
#
# Environment:
#   QUSI_FUZZ_HARNESSES   harnesses to run (default: all four), e.g. "case_file element_file"
#   QUSI_FUZZ_CORPUS_DIR  keep the grown corpora in DIR/<harness> (long campaigns) instead of a
#                         scratch copy that is deleted
#   QUSI_FUZZ_JOBS        build jobs (default 2)
#   QUSI_FUZZ_CMAKE_ARGS  extra configure arguments (e.g. compiler launchers)
set -euo pipefail

seconds=${1:-30}
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || ((seconds < 1)); then
  echo "fuzz.sh: SECONDS_PER_HARNESS must be a whole number >= 1, got '$seconds'" >&2
  exit 2
fi
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

# clang 14 with libFuzzer and the sanitizer runtimes (shared/PACKAGES.md: clang brings
# libclang-rt-14-dev; both are listed so that a partial install is completed too).
missing=()
for p in clang libclang-rt-14-dev; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "installed" ]] || missing+=("$p")
done
if ((${#missing[@]} > 0)); then
  echo "fuzz.sh: installing ${missing[*]}" >&2
  sudo_cmd=()
  if ((EUID != 0)); then
    command -v sudo >/dev/null || { echo "fuzz.sh: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
    sudo_cmd=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# shellcheck disable=SC2086  # QUSI_FUZZ_CMAKE_ARGS is a list of arguments
cmake --preset fuzz ${QUSI_FUZZ_CMAKE_ARGS:-} >/dev/null
cmake --build --preset fuzz -j "${QUSI_FUZZ_JOBS:-2}"

# Stack traces for undefined behaviour too; stop at the first report of either sanitizer.
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1}

build="$root/build/fuzz"
mkdir -p "$build/artifacts" "$build/logs"
harnesses=${QUSI_FUZZ_HARNESSES:-"element_file case_file forcing_file restart_file"}
failed=()
for h in $harnesses; do
  exe="$build/tests/fuzz/fuzz_$h"
  [[ -x "$exe" ]] || { echo "fuzz.sh: no harness fuzz_$h" >&2; exit 2; }
  work=$(mktemp -d)  # a fresh folder under $TMPDIR (default /tmp) per harness
  if [[ -n "${QUSI_FUZZ_CORPUS_DIR:-}" ]]; then
    corpus="$QUSI_FUZZ_CORPUS_DIR/$h"
    mkdir -p "$corpus"
  else
    corpus="$work/corpus"
    mkdir -p "$corpus"
  fi
  cp -n "$root/tests/fuzz/corpus/$h/"* "$corpus/" 2>/dev/null || true
  args=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
        -artifact_prefix="$build/artifacts/$h-")
  [[ -f "$root/tests/fuzz/dict/$h.dict" ]] && args+=(-dict="$root/tests/fuzz/dict/$h.dict")
  log="$build/logs/$h.log"
  echo "fuzz.sh: fuzz_$h for ${seconds} s (log: $log)" >&2
  set +e
  # The harnesses write their scratch files under TMPDIR; a crash leaves them in $work.
  TMPDIR="$work" "$exe" "${args[@]}" "$corpus" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  size=$(find "$corpus" -type f | wc -l)
  if ((rc == 0)); then
    echo "fuzz.sh: fuzz_$h ok: ${execs:-?} runs, ${rate:-?} exec/s, corpus $size files" >&2
  else
    echo "fuzz.sh: fuzz_$h FAILED (exit $rc); the end of $log:" >&2
    tail -n 40 "$log" >&2
    failed+=("$h")
  fi
  rm -rf "$work"
done

if ((${#failed[@]} > 0)); then
  echo "fuzz.sh: failed: ${failed[*]} (inputs in $build/artifacts/)" >&2
  exit 1
fi
echo "fuzz.sh: all harnesses ran ${seconds} s without a failure" >&2
