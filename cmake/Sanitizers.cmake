# Address and undefined-behaviour sanitizers, switched on by the asan preset.
option(SILOFLOW_SANITIZE "Build with -fsanitize=address,undefined" OFF)
add_library(siloflow_sanitizers INTERFACE)
if(SILOFLOW_SANITIZE)
  target_compile_options(siloflow_sanitizers INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(siloflow_sanitizers INTERFACE -fsanitize=address,undefined)
endif()
