# LDEM: a LAMMPS package for grain-based DEM of transversely isotropic rock.
#
# Builds LAMMPS (from LAMMPS_SOURCE_DIR; tools/ldem fetches 4 Feb 2025 from Debian) with
# src/LDEM compiled in, the ldem-voronoi pre-processor, and the tests.
cmake_minimum_required(VERSION 3.16)
project(ldem CXX C)

set(LAMMPS_SOURCE_DIR "" CACHE PATH "LAMMPS source tree (the one holding cmake/ and src/)")
if(NOT EXISTS "${LAMMPS_SOURCE_DIR}/cmake/CMakeLists.txt")
  message(FATAL_ERROR "LAMMPS_SOURCE_DIR='${LAMMPS_SOURCE_DIR}' is not a LAMMPS source tree. "
    "Run 'tools/ldem setup' (fetches LAMMPS 4 Feb 2025 through apt) or pass "
    "-DLAMMPS_SOURCE_DIR=/path/to/lammps.")
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# ---- sanitizers: tools/ldem test --sanitize configures a separate build with this on ---
option(LDEM_SANITIZE "Build LAMMPS, LDEM, the pre-processor and the tests with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(LDEM_SANITIZE)
  # every translation unit, LAMMPS' own included, so that an overrun of a buffer LAMMPS
  # allocates (exchange, border, restart) is caught where it happens; any UB report aborts
  set(LDEM_SANITIZER_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=all)
  add_compile_options(${LDEM_SANITIZER_FLAGS})
  add_link_options(${LDEM_SANITIZER_FLAGS})
endif()

# ---- LAMMPS itself, with the packages LDEM combines with ------------------------------
set(BUILD_MPI ON CACHE BOOL "" FORCE)
set(BUILD_SHARED_LIBS ON CACHE BOOL "liblammps.so, needed by LAMMPS' Python module" FORCE)
set(BUILD_OMP OFF CACHE BOOL "" FORCE)
set(PKG_GRANULAR ON CACHE BOOL "pair granular, fix wall/gran, fix damping/cundall" FORCE)
set(PKG_BPM ON CACHE BOOL "bpm/rotational, the reference bond style for benchmarks" FORCE)
set(PKG_RIGID ON CACHE BOOL "fix rigid: loading platens that may slide sideways (examples/asan_ucs)" FORCE)
set(LAMMPS_EXCEPTIONS ON CACHE BOOL "" FORCE)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
add_subdirectory(${LAMMPS_SOURCE_DIR}/cmake ${CMAKE_BINARY_DIR}/lammps)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# ---- LDEM geometry and constitutive kernels (no LAMMPS dependency) -------------------
# Shared by the LAMMPS styles, the pre-processor and the unit tests.
set(LDEM_DIR ${PROJECT_SOURCE_DIR}/src/LDEM)
set(LDEM_CORE_SOURCES ${LDEM_DIR}/ldem_polyhedron.cpp ${LDEM_DIR}/ldem_split.cpp
                      ${LDEM_DIR}/ldem_estimator.cpp)
add_library(ldem_core STATIC ${LDEM_CORE_SOURCES})
target_include_directories(ldem_core PUBLIC ${LDEM_DIR})
target_link_libraries(ldem_core PUBLIC Eigen3::Eigen)
target_compile_options(ldem_core PRIVATE -Wall -Wextra)

# ---- src/LDEM compiled into LAMMPS, registered the way LAMMPS registers a package -----
file(GLOB LDEM_STYLE_SOURCES CONFIGURE_DEPENDS ${LDEM_DIR}/*.cpp)
list(REMOVE_ITEM LDEM_STYLE_SOURCES ${LDEM_CORE_SOURCES})
target_sources(lammps PRIVATE ${LDEM_STYLE_SOURCES})
target_include_directories(lammps PRIVATE ${LDEM_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(lammps PRIVATE ldem_core)
set(LAMMPS_STYLE_HEADERS_DIR ${CMAKE_BINARY_DIR}/lammps/styles)
RegisterStyles(${LDEM_DIR})
RegisterPackages(${LDEM_DIR})
GenerateStyleHeaders(${LAMMPS_STYLE_HEADERS_DIR})
GeneratePackagesHeaders(${LAMMPS_STYLE_HEADERS_DIR})

# list LDEM among the installed packages (lmp -h, info config)
# (LAMMPS' STANDARD_PACKAGES list is set inside its own directory scope, not here)
set(_pkgs BPM GRANULAR RIGID)
set(_hdr "#ifndef LMP_INSTALLED_PKGS_H\n#define LMP_INSTALLED_PKGS_H\n")
set(_hdr "${_hdr}const char * LAMMPS_NS::LAMMPS::installed_packages[] =  {\n")
foreach(PKG ${_pkgs})
  if(PKG_${PKG})
    set(_hdr "${_hdr}  \"${PKG}\",\n")
  endif()
endforeach()
set(_hdr "${_hdr}  \"LDEM\",\n  NULL\n};\n#endif\n\n")
file(WRITE "${LAMMPS_STYLE_HEADERS_DIR}/lmpinstalledpkgs.h.tmp" "${_hdr}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different
  "${LAMMPS_STYLE_HEADERS_DIR}/lmpinstalledpkgs.h.tmp" "${LAMMPS_STYLE_HEADERS_DIR}/lmpinstalledpkgs.h")

# ---- the Voronoi pre-processor --------------------------------------------------------
add_subdirectory(tools/voronoi)

# ---- tests ----------------------------------------------------------------------------
enable_testing()
add_subdirectory(unittest)
