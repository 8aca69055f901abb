# The commands that the Python module calls as well (python/CMakeLists.txt), compiled
# once for both: none of them depends on MPI (mpi_study.cpp does, and is compiled for
# each, with and without it).
add_library(pztsim_cli_commands OBJECT cmd_design.cpp cmd_montecarlo.cpp cmd_report.cpp cmd_tune.cpp cmd_bound.cpp
  cmd_bode.cpp)
target_link_libraries(pztsim_cli_commands PUBLIC pztsim_scenarios pztsim_output pztsim_controllers pztsim_models
  pztsim_core PRIVATE pztsim_warnings)
# cmd_report finds the plotting scripts of output/ from the source tree.
target_compile_definitions(pztsim_cli_commands PRIVATE PZTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(pztsim main.cpp cmd_run.cpp cmd_plot.cpp mpi_study.cpp)
target_link_libraries(pztsim PRIVATE pztsim_cli_commands pztsim_scenarios pztsim_output pztsim_controllers
  pztsim_models pztsim_core CLI11::CLI11 pztsim_warnings)
target_compile_definitions(pztsim PRIVATE PZTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# MPI for studies across processes (cli/mpi_study.hpp): linked into the program only;
# MPI_Init runs only under an MPI launcher.
if(PZTSIM_MPI)
  target_link_libraries(pztsim PRIVATE MPI::MPI_C)
  target_compile_definitions(pztsim PRIVATE PZTSIM_HAVE_MPI=1)
endif()
