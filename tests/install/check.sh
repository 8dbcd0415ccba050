#!/usr/bin/env bash
# ctest Install.PrefixExampleAndReproduce: installs the build to a temporary
# prefix, builds tests/install/ (a user's project: find_package(comanip),
# comanip::comanip) against it and checks that its simulation rows equal the
# installed program's byte for byte, runs the installed `comanip reproduce
# --only fig4` from a directory without studies/ and checks it read the
# installed studies, and imports the installed Python module.
# Usage: check.sh BUILD_DIR SOURCE_DIR CXX CXX_FLAGS LAUNCHER PYTHON_DIR PYTHON
set -euo pipefail
build=$1 src=$2 cxx=$3 cxxflags=$4 launcher=$5 pydir=$6 python=$7
work=$(mktemp -d "${TMPDIR:-/tmp}/comanip-install-XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >"$work/install.log"
test -x "$prefix/bin/comanip"
test -f "$prefix/share/comanip/studies/fig4.toml"
test -f "$prefix/include/comanip/version.hpp"

cmake -S "$src/tests/install" -B "$work/example" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_CXX_FLAGS="$cxxflags" ${launcher:+-DCMAKE_CXX_COMPILER_LAUNCHER="$launcher"} \
  >"$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/example" >"$work/build.log" || { cat "$work/build.log"; exit 1; }

mkdir "$work/elsewhere"
cd "$work/elsewhere"
"$work/example/example" example.csv
"$prefix/bin/comanip" simulate --scenario fig8 --set run.integrator=odeint --out cli.csv 2>/dev/null
grep -v '^#' example.csv >example.rows
grep -v '^#' cli.csv >cli.rows
test "$(wc -l <cli.rows)" -gt 100
cmp example.rows cli.rows
echo "install: example project rows = installed comanip's rows ($(wc -l <cli.rows) lines)"

"$prefix/bin/comanip" reproduce --only fig4 --out repro 2>reproduce.err || { cat reproduce.err; exit 1; }
grep -q "from $prefix/share/comanip/studies" reproduce.err || { echo "did not use the installed studies:"; cat reproduce.err; exit 1; }
test -f repro/report.md && test -f repro/fig4/metrics.csv && test -f repro/fig4/fig4.png
echo "install: installed comanip reproduce --only fig4 ok"

if [ -n "$pydir" ]; then
  # COMANIP_PRELOAD: the ASan runtime under the asan preset (tests/CMakeLists.txt)
  PYTHONPATH="$prefix/$pydir" LD_PRELOAD="${COMANIP_PRELOAD:-}" ASAN_OPTIONS=detect_leaks=0 "$python" -c "
import comanip, sys
assert comanip.__file__.startswith('$prefix'), comanip.__file__
r = comanip.simulate(scenario='fig8', integrator='odeint')
print('install: python module from', comanip.__file__, r.status, len(r.t), 'rows')
p = comanip.reproduce(out='pyrepro', only=['fig4'], no_plots=True)
assert p['studies'] == '$prefix/share/comanip/studies' and p['failures'] == 0, p
print('install: installed module reproduce(only=[\'fig4\']) used', p['studies'])
"
test -f pyrepro/report.md && test -f pyrepro/fig4/metrics.csv
fi
