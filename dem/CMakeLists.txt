# silo::dem — the soft-disk DEM silo (contact law, neighbour lists, integrator, discharge runs).
file(GLOB_RECURSE DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(silo_dem STATIC ${DEM_SOURCES})
add_library(silo::dem ALIAS silo_dem)
target_include_directories(silo_dem PUBLIC ${PROJECT_SOURCE_DIR})
# The step loops' reductions (largest displacement, mass crossing the orifice) vectorise only if
# the compiler may reorder them; no NaN or infinity is produced or tested in this file.
set_source_files_properties(silo_system.cpp PROPERTIES COMPILE_OPTIONS
  "-fno-trapping-math;-fno-signed-zeros;-ffinite-math-only;-fassociative-math")
target_link_libraries(silo_dem PUBLIC silo::compare Threads::Threads
  PRIVATE siloflow_warnings siloflow_sanitizers siloflow_arch)
