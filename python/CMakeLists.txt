# The Python module `pztsim` (docs/python.md): the package build/python/pztsim/,
# __init__.py (the Python side: the run objects, the DataFrame) beside _core, the
# extension built with pybind11 from the same libraries as the program.
# The program's commands that the module calls are compiled into it too (without MPI:
# a study from Python runs on the engine's threads).
pybind11_add_module(pztsim_python MODULE NO_EXTRAS module.cpp ${PROJECT_SOURCE_DIR}/cli/cmd_design.cpp
  ${PROJECT_SOURCE_DIR}/cli/cmd_montecarlo.cpp ${PROJECT_SOURCE_DIR}/cli/mpi_study.cpp
  ${PROJECT_SOURCE_DIR}/cli/cmd_report.cpp ${PROJECT_SOURCE_DIR}/cli/cmd_bound.cpp ${PROJECT_SOURCE_DIR}/cli/cmd_tune.cpp)
# cmd_report finds the plotting scripts of output/ from the source tree, as the program does.
target_compile_definitions(pztsim_python PRIVATE PZTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(pztsim_python PRIVATE pztsim_scenarios pztsim_output pztsim_controllers pztsim_models
  pztsim_core pztsim_warnings)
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
