#!/usr/bin/env bash
# Installs every Debian package datnav needs. Idempotent: installs only what is
# missing, and prints what it installed. Runs as root, or through sudo.
set -euo pipefail

# libopenblas0-pthread: OpenBLAS behind libblas.so.3 (Debian's alternatives, where it
# has the highest priority), which LibTorch's CPU matrix products call; the reference
# BLAS it replaces made the learner 10-15x slower at training batch sizes (docs/dat.md,
# bench_dat). datnav sets it to one thread per caller. Its sequential build,
# libopenblas0-serial, has no locking and gets products wrong when eval workers call it
# at once: datnav then runs LibTorch forwards one at a time; it is installed for the
# test of that (test_dat_blas_openblas_sequential), not used.
PACKAGES=(
  build-essential cmake ninja-build pkg-config ccache git
  libbullet-dev libassimp-dev libminizip-dev
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libgles-dev
  libopencv-dev libeigen3-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev zlib1g-dev libhdf5-dev libmeshoptimizer-dev
  libtorch-dev libsleef-dev  # SLEEF: the attention's softmax (agent/dat/src/softmax.h)
  libdnnl-dev  # oneDNN: the detector's and encoder's frames (agent/dat/src/conv_stack.h)
  libopenblas0-pthread libopenblas0-serial
  sweethome3d-furniture
  python3 python3-numpy python3-h5py python3-torch
  pybind11-dev python3-dev python3-pytest  # the Python module and its tests (docs/python.md)
  # datnav video writes MP4 (fourcc mp4v) through libopencv-videoio's ffmpeg backend (in
  # libopencv-dev); tools/plot.py and tools/report.py use matplotlib; the report test
  # opens the page in headless Chromium.
  python3-matplotlib chromium
  # datnav submit's test runs a 4-shard evaluation through a real Slurm on localhost.
  slurm-wlm munge
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2
    exit 1
  fi
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install-deps: installed ${missing[*]}"
