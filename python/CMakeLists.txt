# The Python module `pztsim` (docs/python.md): the package build/python/pztsim/,
# __init__.py (the Python side: the run objects, the DataFrame) beside _core, the
# extension built with pybind11 from the same libraries as the program.
# The program's commands that the module calls are linked into it: their objects
# (pztsim_cli_commands, cli/CMakeLists.txt, the program's own), and mpi_study.cpp
# compiled again without MPI (a study from Python runs on the engine's threads).
pybind11_add_module(pztsim_python MODULE NO_EXTRAS module.cpp ${PROJECT_SOURCE_DIR}/cli/mpi_study.cpp)
target_link_libraries(pztsim_python PRIVATE pztsim_cli_commands pztsim_scenarios pztsim_output pztsim_controllers
  pztsim_models pztsim_core pztsim_warnings)
target_include_directories(pztsim_python PRIVATE ${PROJECT_SOURCE_DIR})
set(PZTSIM_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "where the pztsim Python package is built")
# PZTSIM_SHARED_HDF5: the shared libhdf5 (the static archive the program links is not
# position-independent; CMakeLists.txt, pztsim_hdf5).
set_target_properties(pztsim_python PROPERTIES OUTPUT_NAME _core PZTSIM_SHARED_HDF5 ON
  LIBRARY_OUTPUT_DIRECTORY ${PZTSIM_PYTHON_DIR}/pztsim)
# __init__.py is copied at build time, so that an edit reaches the package without a
# new configure.
add_custom_target(pztsim_python_package ALL DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pztsim/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/pztsim/__init__.py
          ${PZTSIM_PYTHON_DIR}/pztsim/__init__.py)
add_dependencies(pztsim_python pztsim_python_package)
