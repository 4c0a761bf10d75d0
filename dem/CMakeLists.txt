# silo::dem — the soft-disk DEM silo (contact law, neighbour lists, integrator, discharge runs).
file(GLOB_RECURSE DEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(silo_dem STATIC ${DEM_SOURCES})
add_library(silo::dem ALIAS silo_dem)
target_include_directories(silo_dem PUBLIC ${PROJECT_SOURCE_DIR})
# The step loops' reductions (largest displacement, mass crossing the orifice) vectorise only if
# the compiler may reorder them; no NaN or infinity is produced or tested in this file.
set_source_files_properties(silo_system.cpp PROPERTIES COMPILE_OPTIONS
  "-fno-trapping-math;-fno-signed-zeros;-ffinite-math-only;-fassociative-math")
# The pair kernel's variants (dem/pair_kernel.hpp): one loop, three instruction sets, chosen at run
# time. No reassociation (the loop has no reductions); sqrt needs no errno (d2 > 0), so it
# vectorises. The options come after -march=native and override it per file.
set(DEM_KERNEL_COMMON "-fno-math-errno;-fno-trapping-math;-fopenmp-simd")
set_source_files_properties(pair_kernel_avx512.cpp PROPERTIES COMPILE_OPTIONS
  "${DEM_KERNEL_COMMON};-mavx512f;-mavx512dq;-mavx512vl;-mavx2;-mfma;-mprefer-vector-width=512")
set_source_files_properties(pair_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS
  "${DEM_KERNEL_COMMON};-mno-avx512f;-mavx2;-mfma;-mprefer-vector-width=256")
set_source_files_properties(pair_kernel_scalar.cpp PROPERTIES COMPILE_OPTIONS
  "${DEM_KERNEL_COMMON};-fno-tree-vectorize")
# One run over several cores (SiloSystem::set_threads, --threads-per-run): an OpenMP team per step.
# libgomp comes with g++ (Debian's libgomp1), so no package is added.
find_package(OpenMP REQUIRED COMPONENTS CXX)
target_link_libraries(silo_dem PUBLIC silo::compare Threads::Threads
  PRIVATE siloflow_warnings siloflow_sanitizers siloflow_arch OpenMP::OpenMP_CXX)
