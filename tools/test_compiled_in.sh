#!/usr/bin/env bash
# Cluster route, tested: build LAMMPS from Debian's `lammps` source package
# (trixie) with the lammps-cohesive styles compiled in, twice, and run the
# physics tests against each lmp:
#   mpi     with Open MPI: the physics tests and the MPI ones on 2 ranks
#           (mpirun), build dir build/compiled-in/build
#   serial  -DBUILD_MPI=off (LAMMPS's serial MPI stand-in, STUBS/mpi.h, as in
#           LAMMPS's own unit tests and many laptop builds): the physics
#           tests on one rank (-m "not mpi"), build dir build/compiled-in/build-serial
# Both compile the same source tree, into which tools/build_lammps.sh links
# the style files.
#
#   tools/test_compiled_in.sh            (as root on Debian/Ubuntu: installs Open MPI)
#   LAMMPS_SOURCE_DIR=/path/to/lammps tools/test_compiled_in.sh   (your own tree)
#   COHESIVE_BUILDS=serial tools/test_compiled_in.sh              (one of the two)
#
# Needs the project's venv (make install) for pytest; run from anywhere.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
work=$here/build/compiled-in
mkdir -p "$work"

builds=${COHESIVE_BUILDS:-mpi serial}
for b in $builds; do
  case $b in
    mpi | serial) ;;
    *) echo "error: COHESIVE_BUILDS takes mpi and/or serial, got '$b'" >&2; exit 2 ;;
  esac
done

# --- Open MPI (the site MPI of most clusters), for the mpi build
if [[ " $builds " == *" mpi "* ]] &&
  { [ ! -x /usr/bin/mpicxx ] || ! /usr/bin/mpicxx --showme:version >/dev/null 2>&1; }; then
  if [ "$(id -u)" != 0 ]; then
    echo "error: Open MPI not found (/usr/bin/mpicxx); install libopenmpi-dev openmpi-bin" >&2
    exit 2
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libopenmpi-dev openmpi-bin >/dev/null
fi

# --- LAMMPS sources: Debian's source package of the trixie suite
if [ -z "${LAMMPS_SOURCE_DIR:-}" ]; then
  if ! ls "$work"/src/lammps-*/cmake/CMakeLists.txt >/dev/null 2>&1; then
    if [ "$(id -u)" != 0 ]; then
      echo "error: set LAMMPS_SOURCE_DIR, or run as root to fetch Debian's lammps sources" >&2
      exit 2
    fi
    # a deb-src entry derived from the machine's own Debian sources
    list=/etc/apt/sources.list.d/lammps-cohesive-src.sources
    if [ ! -f "$list" ]; then
      awk 'BEGIN{RS=""; ORS="\n\n"} /Suites:/ {print; exit}' /etc/apt/sources.list.d/debian.sources \
        | sed -e 's/^Types: .*/Types: deb-src/' -e 's/^Suites: .*/Suites: trixie/' > "$list"
    fi
    apt-get update -qq
    version=$(apt-cache showsrc lammps | awk '/^Version:/ {print $2}' | sort -V | tail -1)
    echo "fetching Debian source package lammps $version"
    mkdir -p "$work/src"
    (cd "$work/src" && apt-get source --download-only "lammps=$version" >/dev/null 2>&1 || true)
    orig=$(ls "$work"/src/lammps_*.orig.tar.* | sed -n 1p)
    tar -C "$work/src" -xf "$orig"
  fi
  LAMMPS_SOURCE_DIR=$(dirname "$(ls -d "$work"/src/lammps-*/cmake | sed -n 1p)")
fi
echo "LAMMPS source tree: $LAMMPS_SOURCE_DIR"

# the tests run against each build: the physics tests on one rank, and
# (mpi build only) those marked mpi, on 2 ranks
TESTS=(tests/test_build.py tests/test_collision.py tests/test_static_law.py
  tests/test_friction.py tests/test_gear.py tests/test_gear_inverse.py tests/test_equivalence.py
  tests/test_cell_equivalence.py tests/test_history_capacity.py tests/test_history_migration.py
  tests/test_split_runs.py tests/test_processor_grids.py tests/test_neighcheck.py)

# lmp -h of a build: the first lines and the project's styles it lists
show_help() {
  # write the help to a file first: `lmp -h | head` dies of SIGPIPE under pipefail
  "$1" -h > "$2"
  sed -n 1,3p "$2"
  grep -E "^MPI v" "$2" || true
  grep -E -w -o "cohesive|gear/sphere|shear/dilate|contact/local|flow/control|check_var" "$2" | sort -u | tr '\n' ' '
  echo
}

for b in $builds; do
  start=$SECONDS
  if [ "$b" = mpi ]; then
    # --- Open MPI build; DIPOLE only for a test's atom style
    tools/build_lammps.sh "$LAMMPS_SOURCE_DIR" "$work/build" \
      -DMPI_CXX_COMPILER=/usr/bin/mpicxx -DPKG_DIPOLE=on
    lmp=$work/build/lmp
    show_help "$lmp" "$work/lmp-help.txt"
    built=$SECONDS
    # --- the same physics tests, and the MPI ones on 2 ranks with mpirun
    launcher="/usr/bin/mpirun --oversubscribe"   # Open MPI, whatever PATH says
    [ "$(id -u)" = 0 ] && launcher="$launcher --allow-run-as-root"
    COHESIVE_LMP=$lmp COHESIVE_MPIEXEC=$launcher .venv/bin/python -m pytest -q "${TESTS[@]}"
  else
    # --- serial build: LAMMPS's MPI stand-in instead of an MPI library
    tools/build_lammps.sh "$LAMMPS_SOURCE_DIR" "$work/build-serial" \
      -DBUILD_MPI=off -DPKG_DIPOLE=on
    lmp=$work/build-serial/lmp
    show_help "$lmp" "$work/lmp-serial-help.txt"
    if ! grep -q "MPI STUBS" "$work/lmp-serial-help.txt"; then
      echo "error: $lmp is not a serial build (no 'MPI STUBS' in lmp -h)" >&2
      exit 1
    fi
    built=$SECONDS
    # --- the physics tests on one rank; no mpirun for a serial lmp
    COHESIVE_LMP=$lmp .venv/bin/python -m pytest -q -m "not mpi" "${TESTS[@]}"
  fi
  echo "compiled-in $b: build $((built - start)) s, tests $((SECONDS - built)) s"
done
