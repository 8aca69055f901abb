file(GLOB PZTSIM_SCENARIOS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pztsim_scenarios ${PZTSIM_SCENARIOS_SOURCES})
target_link_libraries(pztsim_scenarios PUBLIC pztsim_output pztsim_controllers pztsim_models pztsim_core yaml-cpp PRIVATE ${PZTSIM_NLOPT} pztsim_warnings)
