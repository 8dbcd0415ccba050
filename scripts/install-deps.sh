#!/usr/bin/env bash
# Installs exactly the Debian 12 packages that comanip's build, tests, plots
# and benchmarks need. Idempotent; runs as root or through sudo.
set -euo pipefail

packages=(
  build-essential cmake git pkg-config
  libeigen3-dev          # Eigen3
  libsundials-dev        # SUNDIALS 6.4: CVODE, serial N_Vector, dense solver
  libnlopt-cxx-dev       # NLopt (C++ API)
  libsleef-dev           # SLEEF: the SIMD lanes' vector pow, sin and cos (src/comanip/integrate/lane_simd.hpp)
  libmpfi-dev            # MPFI: rigorous interval arithmetic of the certified-set prover and checker (src/comanip/verify/)
  libboost-dev           # Boost.Odeint (header-only): the tests' second Dormand-Prince 5(4)
  libgtest-dev           # GoogleTest
  libcli11-dev           # CLI11
  libtomlplusplus-dev    # toml++
  libfmt-dev             # fmt
  libbenchmark-dev       # Google Benchmark (bench/)
  libxsimd-dev libhwy-dev  # xsimd 8.1, Highway 1.0.3: only bench/simd_library_bench.cpp, the lanes' sin/cos and pow against them
  libopenmpi-dev openmpi-bin  # MPI build option
  python3 python3-matplotlib python3-numpy  # plots
  python3-scipy          # bench/peers.py: SciPy peers of the benchmarks
  python3-dev pybind11-dev python3-pybind11 python3-pytest  # the Python module (python/) and its tests (tests/python/)
  clang libclang-rt-14-dev libomp-dev  # fuzz/ (scripts/fuzz.sh): clang, its libFuzzer runtime and OpenMP
)

if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
