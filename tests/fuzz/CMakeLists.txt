# libFuzzer targets (PZTSIM_BUILD_FUZZ, clang): one executable per fuzz_*.cpp, with
# the seed corpus and dictionary of each generated into this build directory by
# tools/fuzz_seeds.py from the example scenarios. `make fuzz` builds and runs them
# (tools/run-fuzz.sh); `cmake --build build-fuzz --target fuzz_targets` builds them.
# The script needs Debian's python3-yaml, as the reference checks of tests/ do.

set(PZTSIM_FUZZ_TARGETS quantity set_path schema)
file(GLOB _examples CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/examples/*.yaml)
set(_seed_stamp ${CMAKE_CURRENT_BINARY_DIR}/seeds.stamp)
set(_dicts)
foreach(t ${PZTSIM_FUZZ_TARGETS})
  list(APPEND _dicts ${CMAKE_CURRENT_SOURCE_DIR}/${t}.dict)
endforeach()
add_custom_command(
  OUTPUT ${_seed_stamp}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/seeds
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/fuzz_seeds.py ${CMAKE_CURRENT_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR} ${_examples}
  COMMAND ${CMAKE_COMMAND} -E touch ${_seed_stamp}
  DEPENDS ${PROJECT_SOURCE_DIR}/tools/fuzz_seeds.py ${_examples} ${_dicts}
  COMMENT "Fuzz seeds and dictionaries from scenarios/examples"
  VERBATIM)
add_custom_target(fuzz_seeds DEPENDS ${_seed_stamp})

add_custom_target(fuzz_targets)
foreach(t ${PZTSIM_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_include_directories(fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${t} PRIVATE pztsim_scenarios pztsim_warnings)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,${PZTSIM_FUZZ_SANITIZERS})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,${PZTSIM_FUZZ_SANITIZERS})
  add_dependencies(fuzz_targets fuzz_${t} fuzz_seeds)
endforeach()
