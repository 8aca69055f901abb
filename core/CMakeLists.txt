add_library(pztsim_core
  placeholder.cpp
)
target_include_directories(pztsim_core PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(pztsim_core
  PUBLIC Eigen3::Eigen Boost::headers SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
         SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
  PRIVATE pztsim_warnings)
