cmake_minimum_required(VERSION 3.25)
project(pztsim VERSION 0.1.0 LANGUAGES C CXX Fortran)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PZTSIM_WERROR "Treat warnings in pztsim's own code as errors" OFF)
option(PZTSIM_SANITIZE "Build with address and undefined-behaviour sanitizers (any finding aborts)" OFF)
option(PZTSIM_TSAN "Build with ThreadSanitizer (make test-tsan; any finding fails the test)" OFF)
option(PZTSIM_COVERAGE "Build with gcov instrumentation for make coverage" OFF)
option(PZTSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
# The test suites compile in batches (CMake's unity build): the test files of a folder
# instantiate the same Eigen and GoogleTest templates, which a batch instantiates once.
# docs/reliability.md has the build times; OFF compiles each test file on its own.
option(PZTSIM_UNITY_TESTS "Compile the test sources in unity batches (faster full build)" ON)
set(PZTSIM_UNITY_BATCH 8 CACHE STRING "Test sources per unity batch (PZTSIM_UNITY_TESTS)")
option(PZTSIM_BUILD_BENCH "Build the benchmarks in bench/" OFF)
option(PZTSIM_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz/ (needs clang; see `make fuzz`)" OFF)

# --- dependencies (Debian packages; tools/install-deps.sh installs them) ---
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(yaml-cpp 0.7 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(HDF5 1.10 REQUIRED COMPONENTS C)
# Start-up (docs/performance.md): Debian's shared libhdf5 links libcurl (for its
# read-only S3 driver), which loads GnuTLS, Kerberos, LDAP and some 30 more shared
# libraries: about 9 ms of CPU at every process start here, more than the 32 runs of
# paper_table1 take with the exact solver. The static archive of the same package
# (libhdf5-dev) brings only the objects pztsim calls, and no curl. pztsim_hdf5 is
# the HDF5 that pztsim's code links: that archive when it is there, else HDF5::HDF5.
option(PZTSIM_STATIC_HDF5 "Link the static archive of HDF5 (faster start-up)" ON)
add_library(pztsim_hdf5 INTERFACE)
string(REGEX REPLACE "\\.so$" ".a" PZTSIM_HDF5_ARCHIVE "${HDF5_C_LIBRARY_hdf5}")
if(PZTSIM_STATIC_HDF5 AND EXISTS "${PZTSIM_HDF5_ARCHIVE}" AND NOT PZTSIM_HDF5_ARCHIVE STREQUAL HDF5_C_LIBRARY_hdf5)
  find_package(Threads REQUIRED)
  target_include_directories(pztsim_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
  target_compile_definitions(pztsim_hdf5 INTERFACE ${HDF5_DEFINITIONS})
  # A target whose property PZTSIM_SHARED_HDF5 is on (the Python module: a shared
  # object cannot link the archive, which is not position-independent) links the
  # shared library instead.
  set(_shared "$<BOOL:$<TARGET_PROPERTY:PZTSIM_SHARED_HDF5>>")
  foreach(_lib "${PZTSIM_HDF5_ARCHIVE}" ${HDF5_C_LIBRARY_sz} ${HDF5_C_LIBRARY_z} ${HDF5_C_LIBRARY_m} ${CMAKE_DL_LIBS}
          Threads::Threads)
    target_link_libraries(pztsim_hdf5 INTERFACE "$<$<NOT:${_shared}>:${_lib}>")
  endforeach()
  target_link_libraries(pztsim_hdf5 INTERFACE "$<${_shared}:HDF5::HDF5>")
  message(STATUS "pztsim: HDF5 linked statically from ${PZTSIM_HDF5_ARCHIVE}")
else()
  target_link_libraries(pztsim_hdf5 INTERFACE HDF5::HDF5)
endif()
find_package(LAPACK REQUIRED)
find_package(BLAS REQUIRED)
# OpenMPI (Debian libopenmpi-dev, openmpi-bin) for `mpirun pztsim montecarlo`; the
# option is on when MPI is found (tools/install-deps.sh installs it).
find_package(MPI COMPONENTS C)
option(PZTSIM_MPI "Build pztsim montecarlo with MPI (studies across processes and machines)" ${MPI_C_FOUND})
if(PZTSIM_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "PZTSIM_MPI is ON but no MPI was found: install libopenmpi-dev (bash tools/install-deps.sh)")
endif()

# SUNDIALS 6.4: CVODE with the serial N_Vector and the dense matrix / solver.
# NLopt (Debian libnlopt-dev) for pztsim tune: its C API, whose CMake config is
# NLopt::nlopt (libnlopt-cxx-dev ships a second config of the same package name,
# NLopt::nlopt_cxx, for the C++ wrapper; either library holds the C API).
find_package(NLopt 2.7 CONFIG REQUIRED)
if(TARGET NLopt::nlopt)
  set(PZTSIM_NLOPT NLopt::nlopt)
else()
  set(PZTSIM_NLOPT NLopt::nlopt_cxx)
endif()
# COIN-OR CLP 1.17 (Debian coinor-libclp-dev) for pztsim bound (the linear programs of
# the time-optimal bound) and as the reference QP solver of the MPC's tests. Debian's
# CLP ships pkg-config files only (clp.pc), no CMake config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CLP REQUIRED IMPORTED_TARGET clp>=1.17)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)

# SLICOT ships no CMake or pkg-config file: find the library by hand.
find_library(SLICOT_LIBRARY NAMES slicot REQUIRED)
add_library(pztsim_slicot INTERFACE)
target_link_libraries(pztsim_slicot INTERFACE ${SLICOT_LIBRARY} LAPACK::LAPACK BLAS::BLAS gfortran)

# Random123 (Philox, for core/random.hpp) is header-only and ships no CMake or
# pkg-config file either: find its header by hand. SYSTEM: its headers are not held
# to pztsim's warnings (they narrow integers in ways -Wconversion reports).
find_path(RANDOM123_INCLUDE_DIR NAMES Random123/philox.h DOC "directory that holds Random123/philox.h")
if(NOT RANDOM123_INCLUDE_DIR)
  message(FATAL_ERROR "Random123 not found (no Random123/philox.h): install the Debian package "
                      "librandom123-dev (bash tools/install-deps.sh), or give -DRANDOM123_INCLUDE_DIR=DIR")
endif()
add_library(pztsim_random123 INTERFACE)
target_include_directories(pztsim_random123 SYSTEM INTERFACE ${RANDOM123_INCLUDE_DIR})

# --- warnings for the project's own code ---
add_library(pztsim_warnings INTERFACE)
target_compile_options(pztsim_warnings INTERFACE -Wall -Wextra -Wshadow -Wconversion -Wno-sign-conversion
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)  # GCC 12 false positives in std::string (GCC bug 105651)
if(PZTSIM_WERROR)
  target_compile_options(pztsim_warnings INTERFACE -Werror)
endif()
# Sanitizers apply to everything pztsim compiles (its libraries, the CLI and the
# tests); Debian's libraries stay uninstrumented. -fno-sanitize-recover=all makes
# every UBSan finding fatal, so that a finding fails its test instead of printing.
if(PZTSIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
if(PZTSIM_TSAN)
  if(PZTSIM_SANITIZE)
    message(FATAL_ERROR "PZTSIM_TSAN and PZTSIM_SANITIZE exclude each other (ThreadSanitizer cannot run with ASan)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(PZTSIM_COVERAGE)
  add_compile_options(--coverage -fprofile-update=atomic)
  add_link_options(--coverage)
endif()
# compile_commands.json, for clang-tidy (make lint) and editors.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# libFuzzer: the pztsim libraries get coverage instrumentation and the sanitizers,
# the fuzz targets (tests/fuzz/) link the fuzzer's main. Fortran has no such flags:
# SLICOT is a prebuilt library, linked with gfortran's runtime as usual.
if(PZTSIM_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PZTSIM_BUILD_FUZZ needs clang for C and C++ (libFuzzer): configure with "
                        "-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++, or run `make fuzz`")
  endif()
  set(PZTSIM_FUZZ_SANITIZERS address,undefined)
  add_compile_options($<$<COMPILE_LANGUAGE:C,CXX>:-fsanitize=fuzzer-no-link,${PZTSIM_FUZZ_SANITIZERS}>
                      $<$<COMPILE_LANGUAGE:C,CXX>:-fno-sanitize-recover=undefined>
                      $<$<COMPILE_LANGUAGE:C,CXX>:-fno-omit-frame-pointer>)
endif()

# --- the Python module (python/, docs/python.md) ---
# pybind11 (Debian pybind11-dev, with python3-dev) builds the module `pztsim` into
# build/python/ from the same libraries as the program; on by default when pybind11
# is found, off in the sanitizer and fuzz builds (an instrumented module cannot be
# loaded by an uninstrumented interpreter). Debian's /usr/bin/python3 is the
# interpreter, as for the plots: its packages (numpy, pandas, h5py, pytest) are the
# ones the module and its tests use. The libraries are then compiled as position-
# independent code, without semantic interposition (calls inside a library stay
# direct, as in the program's default PIE build), so that the module can link them.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
set(PZTSIM_PYTHON_DEFAULT OFF)
if(pybind11_FOUND AND NOT PZTSIM_SANITIZE AND NOT PZTSIM_TSAN AND NOT PZTSIM_BUILD_FUZZ)
  set(PZTSIM_PYTHON_DEFAULT ON)
endif()
option(PZTSIM_PYTHON "Build the pztsim Python module (pybind11) in build/python/" ${PZTSIM_PYTHON_DEFAULT})
if(PZTSIM_PYTHON AND NOT pybind11_FOUND)
  message(FATAL_ERROR "PZTSIM_PYTHON is ON but pybind11 was not found: install pybind11-dev and python3-dev "
                      "(bash tools/install-deps.sh)")
endif()
if(PZTSIM_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options($<$<COMPILE_LANGUAGE:C,CXX>:-fno-semantic-interposition>)
  message(STATUS "pztsim: the Python module is built into ${CMAKE_BINARY_DIR}/python (pybind11 ${pybind11_VERSION}, "
                 "${Python_EXECUTABLE})")
elseif(NOT pybind11_FOUND)
  message(STATUS "pztsim: pybind11 not found (Debian pybind11-dev): the Python module and its tests are not built")
else()
  message(STATUS "pztsim: the Python module is not built (PZTSIM_PYTHON=OFF)")
endif()

configure_file(core/version.hpp.in ${CMAKE_BINARY_DIR}/generated/pztsim/version.hpp @ONLY)

add_subdirectory(core)
add_subdirectory(models)
add_subdirectory(controllers)
add_subdirectory(scenarios)
add_subdirectory(output)
add_subdirectory(cli)
if(PZTSIM_PYTHON)
  add_subdirectory(python)
endif()

if(PZTSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PZTSIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PZTSIM_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
