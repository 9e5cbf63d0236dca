#!/usr/bin/env bash
# Build LAMMPS from a source tree with the lammps-cohesive styles compiled in
# (cluster route; the pip route loads the same sources as a plugin).
#
#   tools/build_lammps.sh LAMMPS_SOURCE_DIR BUILD_DIR [extra cmake arguments]
#
# LAMMPS_SOURCE_DIR is the top of a LAMMPS source release (it holds cmake/
# and src/).  The style files of this project are linked, not copied, into
# LAMMPS_SOURCE_DIR/src, where LAMMPS's CMake build compiles every *.cpp and
# registers every style header; the plugin glue (cohesive_plugin*) is not
# linked.  MPI is found by CMake (Open MPI, MPICH, or a site module); the
# build enables only what the decks use: EXTRA-FIX (fix deform/pressure of
# the LAMMPS-only comparison route).  Extra arguments go to cmake, e.g.
# -DCMAKE_CXX_COMPILER=mpicxx or -DPKG_OPENMP=on; -DBUILD_MPI=off builds a
# serial lmp with LAMMPS's MPI stand-in (it comes after -DBUILD_MPI=on and
# wins).  Use one BUILD_DIR per configuration: the source tree is shared.
set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: $0 LAMMPS_SOURCE_DIR BUILD_DIR [cmake arguments]" >&2
  exit 2
fi
lammps_dir=$(cd "$1" && pwd)
build_dir=$2
shift 2
here=$(cd "$(dirname "$0")/.." && pwd)

if [ ! -f "$lammps_dir/cmake/CMakeLists.txt" ] || [ ! -d "$lammps_dir/src" ]; then
  echo "error: $lammps_dir is not a LAMMPS source tree (no cmake/CMakeLists.txt or src/)" >&2
  exit 2
fi

# one style per file pair: link every pair_/fix_/compute_ source and header,
# the command check_var, and the version header they share
linked=0
for f in "$here"/src/pair_*.{h,cpp} "$here"/src/fix_*.{h,cpp} "$here"/src/compute_*.{h,cpp} \
  "$here"/src/check_var.{h,cpp} "$here"/src/flow_statistics.{h,cpp} "$here"/src/cohesive_version.h; do
  [ -e "$f" ] || continue
  ln -sf "$f" "$lammps_dir/src/$(basename "$f")"
  linked=$((linked + 1))
done
echo "linked $linked lammps-cohesive files into $lammps_dir/src"

jobs=${JOBS:-$(nproc)}
cmake -S "$lammps_dir/cmake" -B "$build_dir" \
  -DCMAKE_BUILD_TYPE=Release \
  -DBUILD_MPI=on -DBUILD_OMP=off -DBUILD_SHARED_LIBS=off \
  -DPKG_EXTRA-FIX=on \
  -DLAMMPS_EXCEPTIONS=on \
  "$@"
cmake --build "$build_dir" -j "$jobs"
echo "built $build_dir/lmp"
"$build_dir/lmp" -h | grep -E "^(Large-scale|MPI)" || true
