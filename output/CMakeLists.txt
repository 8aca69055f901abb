file(GLOB PZTSIM_OUTPUT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pztsim_output ${PZTSIM_OUTPUT_SOURCES})
target_link_libraries(pztsim_output PUBLIC pztsim_core pztsim_hdf5 PRIVATE pztsim_warnings)
