# Warnings as an INTERFACE target, linked PRIVATE by each siloflow target.
add_library(siloflow_warnings INTERFACE)
target_compile_options(siloflow_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion
  -Wimplicit-fallthrough)
option(SILOFLOW_WERROR "Treat warnings as errors" OFF)
if(SILOFLOW_WERROR)
  target_compile_options(siloflow_warnings INTERFACE -Werror)
endif()
# The DEM kernels are tuned for the build machine unless a portable binary is asked for.
option(SILOFLOW_NATIVE "Compile for the build machine's CPU (-march=native)" ON)
add_library(siloflow_arch INTERFACE)
if(SILOFLOW_NATIVE)
  target_compile_options(siloflow_arch INTERFACE -march=native)
endif()
