# silo::continuum — the mu(I) finite-volume silo on PETSc (DMStag, KSP/SNES) and SUNDIALS (ARKODE).
file(GLOB_RECURSE CONTINUUM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT CONTINUUM_SOURCES)  # bootstrap only: the solver sources arrive with issue 4
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/no_sources.cpp "")
  set(CONTINUUM_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/no_sources.cpp)
endif()
add_library(silo_continuum STATIC ${CONTINUUM_SOURCES})
add_library(silo::continuum ALIAS silo_continuum)
target_include_directories(silo_continuum PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(silo_continuum
  PUBLIC silo::compare PkgConfig::PETSC SUNDIALS::arkode_shared SUNDIALS::nvecpetsc_shared
         SUNDIALS::sunnonlinsolpetscsnes_shared MPI::MPI_CXX
  PRIVATE siloflow_warnings siloflow_sanitizers)
