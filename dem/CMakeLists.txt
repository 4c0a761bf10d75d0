# silo::dem — the soft-disk DEM silo (contact law, neighbour lists, integrator, discharge runs).
file(GLOB_RECURSE DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(silo_dem STATIC ${DEM_SOURCES})
add_library(silo::dem ALIAS silo_dem)
target_include_directories(silo_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(silo_dem PUBLIC silo::compare Threads::Threads
  PRIVATE siloflow_warnings siloflow_sanitizers siloflow_arch)
