#!/usr/bin/env bash
# Installs the Debian 12 packages QuSI-DEM needs, and nothing else.
# Idempotent: when every package is already installed it returns at once,
# without touching apt. Must run as root (or with sudo available) on Debian 12.
set -euo pipefail

packages=(
  # toolchain
  g++ cmake ninja-build pkg-config clang-format git ca-certificates
  # libraries (see docs/dependencies.md for what each is used for)
  libeigen3-dev libsundials-dev libboost-dev libbox2d-dev libhdf5-dev
  libgtest-dev librapidcheck-dev libbenchmark-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  # element generation (meshgen/): projections, Delaunay, GSHHG coastlines
  libproj-dev libcgal-dev gmt-gshhg-low gmt-gshhg-high
  # ensembles over MPI ranks (qusi ensemble, docs/ensembles.md): OpenMPI's headers and
  # libraries for the build (QUSI_MPI), and mpirun for the runs and their tests
  libopenmpi-dev openmpi-bin
  # fuzzing (scripts/fuzz.sh, docs/fuzzing.md): clang 14 and its libFuzzer/sanitizer runtimes
  clang libclang-rt-14-dev
  # reports (run with /usr/bin/python3)
  python3 python3-h5py python3-matplotlib python3-numpy
  # benchmarks (scripts/bench-run.sh): peak resident memory of a run
  time
  # the Python package (python/, docs/python.md): xarray readers (both netCDF engines), floe
  # pictures (Pillow for GIF, ffmpeg for MP4), the pybind11 bindings and their pytest tests;
  # netcdf-bin's ncdump checks that run output is netCDF-4; scripts/make-storm-forcing.py writes
  # its ERA5/CMEMS-style files with python3-netcdf4 (checked by ncdump under ctest)
  python3-xarray python3-h5netcdf python3-netcdf4 python3-pil python3-pytest ffmpeg
  pybind11-dev python3-dev netcdf-bin
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "installed" ]] || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}" >&2
sudo_cmd=()
if ((EUID != 0)); then
  command -v sudo >/dev/null || { echo "install-deps: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done" >&2
