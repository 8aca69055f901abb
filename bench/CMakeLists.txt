find_package(benchmark REQUIRED)
foreach(b bench_paper_table1 bench_hifi_step bench_hdf5_write bench_study_write bench_mpc)
  add_executable(${b} ${b}.cpp bench_main.cpp)
  target_link_libraries(${b} PRIVATE pztsim_scenarios pztsim_output pztsim_controllers
    pztsim_models pztsim_core benchmark::benchmark pztsim_warnings)
  target_compile_definitions(${b} PRIVATE PZTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${b} PRIVATE ${PROJECT_SOURCE_DIR})
endforeach()

# The floor of the Table-1 workload (issue 13): the same 32 runs hand-written, exact
# exponentials between located events, its own HDF5 writer (bench/floor/).
add_executable(floor_paper_table1 floor/floor_paper_table1.cpp)
target_link_libraries(floor_paper_table1 PRIVATE pztsim_controllers pztsim_hdf5 pztsim_warnings)
target_compile_definitions(floor_paper_table1 PRIVATE PZTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(floor_paper_table1 PRIVATE ${PROJECT_SOURCE_DIR})
