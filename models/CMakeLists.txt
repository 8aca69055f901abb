file(GLOB PZTSIM_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pztsim_models ${PZTSIM_MODELS_SOURCES})
target_link_libraries(pztsim_models PUBLIC pztsim_core PRIVATE pztsim_warnings)
