# lammps-cohesive: LAMMPS plugin with the styles of this project
# SPDX-License-Identifier: GPL-2.0-or-later
#
# Builds cohesiveplugin.so against an installed LAMMPS:
#  - the PyPI wheel `lammps` (found through Python; its own CMake config is
#    broken: its LAMMPS::lmp target points at a missing site-packages/lmp), or
#  - a LAMMPS installed from source with -DPKG_PLUGIN=on -DBUILD_SHARED_LIBS=on
#    (found with find_package(LAMMPS); pass -DLAMMPS_DIR=<prefix>/lib/cmake/LAMMPS).
# COHESIVE_LAMMPS selects: auto (wheel if importable, else find_package), wheel, installed.

cmake_minimum_required(VERSION 3.16)
project(lammps_cohesive VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(COHESIVE_LAMMPS "auto" CACHE STRING "Which LAMMPS to build against: auto, wheel, installed")
set_property(CACHE COHESIVE_LAMMPS PROPERTY STRINGS auto wheel installed)

set(COHESIVE_SOURCES
  src/pair_cohesive.cpp
  src/fix_cohesive_history.cpp
  src/compute_contact_local.cpp
  src/fix_gear_sphere.cpp
  src/fix_shear_dilate.cpp
  src/fix_flow_control.cpp
  src/flow_statistics.cpp
  src/check_var.cpp
  src/cohesive_plugin.cpp)

# "2025.7.22.4" (wheel) or "20250204" (installed from source) -> "22 Jul 2025",
# the form of LAMMPS_VERSION that LAMMPS compares
function(cohesive_lammps_version_string numeric out)
  if(numeric MATCHES "^([0-9][0-9][0-9][0-9])([0-9][0-9])([0-9][0-9])$")
    set(numeric "${CMAKE_MATCH_1}.${CMAKE_MATCH_2}.${CMAKE_MATCH_3}")
  endif()
  string(REPLACE "." ";" parts "${numeric}")
  list(LENGTH parts nparts)
  if(nparts LESS 3)
    message(FATAL_ERROR "Cannot parse LAMMPS version '${numeric}'")
  endif()
  list(GET parts 0 year)
  list(GET parts 1 month)
  list(GET parts 2 day)
  set(months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
  math(EXPR month "${month}")
  math(EXPR month_index "${month} - 1")
  list(GET months ${month_index} month_name)
  math(EXPR day "${day}")
  set(${out} "${day} ${month_name} ${year}" PARENT_SCOPE)
endfunction()

set(use_wheel OFF)
if(COHESIVE_LAMMPS STREQUAL "auto" OR COHESIVE_LAMMPS STREQUAL "wheel")
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    execute_process(
      COMMAND "${Python3_EXECUTABLE}" -c
              "import importlib.util, os; s = importlib.util.find_spec('lammps'); print(os.path.dirname(s.origin) if s else '')"
      OUTPUT_VARIABLE LAMMPS_WHEEL_DIR
      OUTPUT_STRIP_TRAILING_WHITESPACE
      RESULT_VARIABLE rc)
    if(rc EQUAL 0 AND EXISTS "${LAMMPS_WHEEL_DIR}/include/lammps/pair.h")
      set(use_wheel ON)
    endif()
  endif()
  if(COHESIVE_LAMMPS STREQUAL "wheel" AND NOT use_wheel)
    message(FATAL_ERROR "COHESIVE_LAMMPS=wheel, but no Python package 'lammps' with headers found")
  endif()
endif()

find_package(MPI REQUIRED COMPONENTS CXX)

add_library(cohesiveplugin MODULE ${COHESIVE_SOURCES})
set_target_properties(cohesiveplugin PROPERTIES PREFIX "" SUFFIX "plugin.so" OUTPUT_NAME "cohesive")
target_include_directories(cohesiveplugin PRIVATE src)
target_compile_options(cohesiveplugin PRIVATE -Wall -Wextra)

if(use_wheel)
  file(STRINGS "${LAMMPS_WHEEL_DIR}/cmake/LAMMPS/LAMMPSConfigVersion.cmake" version_line
       REGEX "set\\(PACKAGE_VERSION \"[0-9.]+\"\\)")
  string(REGEX REPLACE ".*\"([0-9.]+)\".*" "\\1" LAMMPS_NUMERIC_VERSION "${version_line}")
  find_library(LAMMPS_WHEEL_LIBRARY NAMES liblammps.so.0 lammps PATHS "${LAMMPS_WHEEL_DIR}"
               NO_DEFAULT_PATH REQUIRED)
  message(STATUS "Building against the LAMMPS wheel in ${LAMMPS_WHEEL_DIR} (${LAMMPS_NUMERIC_VERSION})")
  target_include_directories(cohesiveplugin PRIVATE "${LAMMPS_WHEEL_DIR}/include/lammps")
  # as the wheel's (unusable) CMake config would: 32-bit tags, 64-bit step counts
  target_compile_definitions(cohesiveplugin PRIVATE LAMMPS_SMALLBIG)
  target_link_libraries(cohesiveplugin PRIVATE "${LAMMPS_WHEEL_LIBRARY}" MPI::MPI_CXX)
else()
  find_package(LAMMPS REQUIRED CONFIG)
  set(LAMMPS_NUMERIC_VERSION "${LAMMPS_VERSION}")
  message(STATUS "Building against installed LAMMPS ${LAMMPS_NUMERIC_VERSION}")
  target_link_libraries(cohesiveplugin PRIVATE LAMMPS::lammps MPI::MPI_CXX)
endif()

cohesive_lammps_version_string("${LAMMPS_NUMERIC_VERSION}" LAMMPS_VERSION_STRING)
target_compile_definitions(cohesiveplugin PRIVATE COHESIVE_LAMMPS_VERSION="${LAMMPS_VERSION_STRING}")

if(SKBUILD)
  # inside the Python package, where cohesive.plugin_dir() and the
  # lammps.plugins entry point look for it
  install(TARGETS cohesiveplugin LIBRARY DESTINATION cohesive/plugins)
else()
  include(GNUInstallDirs)
  install(TARGETS cohesiveplugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/lammps/plugins)
endif()
