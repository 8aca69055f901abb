find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per source folder, so that each can be built on its own:
#   cmake --build build --target test_core
foreach(area core models controllers scenarios output cli reproduction)
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(_srcs)
    add_executable(test_${area} ${_srcs})
    # Unity batches (PZTSIM_UNITY_TESTS): each test file keeps its helpers in a
    # namespace named after it, so that files compiled together do not clash.
    if(PZTSIM_UNITY_TESTS)
      set_target_properties(test_${area} PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE BATCH
        UNITY_BUILD_BATCH_SIZE ${PZTSIM_UNITY_BATCH})
    endif()
    target_include_directories(test_${area} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(test_${area} PRIVATE pztsim_output pztsim_scenarios
      pztsim_controllers pztsim_models pztsim_core pztsim_hdf5 PkgConfig::CLP GTest::gtest_main pztsim_warnings)
    target_compile_definitions(test_${area} PRIVATE
      PZTSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      PZTSIM_BINARY="$<TARGET_FILE:pztsim>")
    # mpirun, for the tests of studies across processes; not under the sanitizers
    # (OpenMPI's own allocations at start-up are reported as leaks).
    if(PZTSIM_MPI AND NOT PZTSIM_SANITIZE AND NOT PZTSIM_TSAN AND MPIEXEC_EXECUTABLE)
      target_compile_definitions(test_${area} PRIVATE PZTSIM_MPIEXEC="${MPIEXEC_EXECUTABLE}")
    endif()
    # Under the sanitizers a test may run a smaller workload (pztsim tune's budget).
    if(PZTSIM_SANITIZE OR PZTSIM_TSAN)
      target_compile_definitions(test_${area} PRIVATE PZTSIM_INSTRUMENTED=1)
    endif()
    add_dependencies(test_${area} pztsim)
    # The tests of the CLI run pztsim in processes of their own, seconds each (pztsim
    # tune's a minute): COST 1 starts them before the others (COST 0, mostly
    # milliseconds), which then fill the end of a parallel ctest.
    if(area STREQUAL "cli")
      set(_cost 1)
    else()
      set(_cost 0)
    endif()
    # PZTSIM_CACHE_DIR=off: every test computes its bounds (no answer from an earlier
    # run's cache on disk); the tests of that cache set their own directory.
    gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 COST ${_cost}
      ENVIRONMENT PZTSIM_CACHE_DIR=off)
  endif()
endforeach()

# `pztsim design --json` against an independent Riccati solution (SciPy's
# solve_continuous_are and brentq), for the shipped example scenarios.
foreach(example paper_table1 paper_table1_printed_bound double_integrator double_integrator_lag)
  add_test(NAME design_vs_scipy.${example}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_design_scipy.py
            $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/${example}.yaml)
endforeach()

# pztsim report's statistics (output/study_report.cpp over core/statistics.cpp)
# against NumPy and SciPy, recomputed from the study file: percentiles and their
# order-statistic intervals, Wilson intervals, paired differences, Spearman, PRCC.
add_test(NAME report_vs_scipy.paper_robustness
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_report_scipy.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/paper_robustness.yaml 400)
add_test(NAME report_vs_scipy.paper_robustness_saltelli
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_report_scipy.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/paper_robustness.yaml 128
          --set montecarlo.method=saltelli)
add_test(NAME report_vs_scipy.omega_sweep
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_report_scipy.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/omega_sweep.yaml)

# The paper's printed design of Section 3.5 (omega = 2 pi 280 with checks: warn,
# rho_1 = 13 at 500 nm) against its printed mu0, mu1, P0, P1 and q1, within 2 %.
add_test(NAME acceptance.printed_design
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_printed_design.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/paper_table1_printed_bound.yaml)

# pztsim design --json for mpc, ptos and cnf against SciPy (expm, solve_discrete_are,
# solve_continuous_lyapunov) and the poles their designs place.
add_test(NAME rival_design_vs_scipy.shootout
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_rival_design_scipy.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/shootout.yaml)

# pztsim bound against the runs: no controller of a shipped scenario with a linear
# plant settles faster than its case's time-optimal bound less the tolerance. The
# replay of the bound's inputs (pztsim bound -o, one more LP per case) is checked on
# three steps of paper_table1 and on the double integrator. The
# higher-order or longer plants use a coarser tolerance (the default 1 us costs
# plant (1) about a minute per case; docs/bound.md).
add_test(NAME bound_replay.paper_table1
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_bound.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/paper_table1.yaml
          "--set=cases=[50 nm, 1 um, 5 um]")
set_tests_properties(bound_replay.paper_table1 PROPERTIES TIMEOUT 300)
foreach(example paper_table1 paper_table1_tuned paper_table1_printed_bound paper_robustness omega_sweep shootout)
  add_test(NAME bound_vs_runs.${example}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_bound.py
            $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/${example}.yaml --no-replay)
  set_tests_properties(bound_vs_runs.${example} PROPERTIES TIMEOUT 300)
endforeach()
add_test(NAME bound_vs_runs.double_integrator
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_bound.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/double_integrator.yaml --tolerance "4 us")
add_test(NAME bound_vs_runs.double_integrator_lag
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_bound.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/double_integrator_lag.yaml --no-replay
          --tolerance "4 us")
add_test(NAME bound_vs_runs.paper_table1_plant1
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_bound.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/paper_table1_plant1.yaml --no-replay
          --tolerance "8 us")
set_tests_properties(bound_vs_runs.double_integrator bound_vs_runs.double_integrator_lag
  bound_vs_runs.paper_table1_plant1 PROPERTIES TIMEOUT 300)

# End-to-end acceptance checks: each script runs pztsim on an example scenario into
# a temporary directory and verifies physical claims from the HDF5 file with its
# own computations (loop width, settling times and sensor noise, model (1)).
foreach(check hysteresis_loop:hysteresis_loop hifi_table1:hifi_table1 bode:hifi_bode)
  string(REPLACE ":" ";" _pair ${check})
  list(GET _pair 0 _name)
  list(GET _pair 1 _scenario)
  add_test(NAME acceptance.${_name}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_${_name}.py
            $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/${_scenario}.yaml)
  set_tests_properties(acceptance.${_name} PROPERTIES TIMEOUT 300)
endforeach()
# plant.pzt.model: prandtl_ishlinskii against the Bouc-Wen stage it is fitted to, on
# the open-loop hysteresis loop through the CLI (loop width within 1 % of the span).
add_test(NAME acceptance.pi_loop
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_pi_loop.py
          $<TARGET_FILE:pztsim> ${PROJECT_SOURCE_DIR}/scenarios/examples/hysteresis_loop.yaml)
set_tests_properties(acceptance.pi_loop PROPERTIES TIMEOUT 300)

# The scripts run pztsim without the bound's cache on disk, as the gtests do.
get_property(_script_tests DIRECTORY PROPERTY TESTS)
if(_script_tests)
  set_tests_properties(${_script_tests} PROPERTIES ENVIRONMENT PZTSIM_CACHE_DIR=off)
endif()

# The Python module (python/, docs/python.md) against the program: tests/python/ under
# pytest, with the module's directory on PYTHONPATH and the program in PZTSIM_CLI.
if(PZTSIM_PYTHON)
  add_test(NAME python_api
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_api PROPERTIES TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${PZTSIM_PYTHON_DIR};PZTSIM_CLI=$<TARGET_FILE:pztsim>;PZTSIM_CACHE_DIR=off;PYTHONDONTWRITEBYTECODE=1")
else()
  message(STATUS "pztsim: the Python module is not built, so its test python_api is not registered")
endif()

# ctest -j starts the tests of the highest COST first. Without the times of an earlier
# run (a fresh build directory has none) it would start these, the longest, last:
# they come after the gtests, and bound_vs_runs.shootout alone then ran for two minutes
# on one core after every other test had ended. COST is about their seconds on two
# busy cores; once ctest has run, the times it measured take over.
set_tests_properties(bound_vs_runs.shootout PROPERTIES COST 120)
set_tests_properties(bound_vs_runs.paper_table1_plant1 PROPERTIES COST 30)
set_tests_properties(acceptance.bode PROPERTIES COST 25)
set_tests_properties(bound_vs_runs.paper_table1 bound_vs_runs.paper_table1_tuned PROPERTIES COST 20)
set_tests_properties(bound_vs_runs.paper_table1_printed_bound acceptance.pi_loop PROPERTIES COST 15)
set_tests_properties(bound_replay.paper_table1 bound_vs_runs.double_integrator_lag
  bound_vs_runs.double_integrator PROPERTIES COST 8)
set_tests_properties(bound_vs_runs.paper_robustness bound_vs_runs.omega_sweep acceptance.hysteresis_loop
  PROPERTIES COST 4)
