# CMake package config for ri (installed to <prefix>/lib/cmake/ri by ffi/install.sh).
#
#   find_package(ri 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE ri::ri)         # static libri.a (+ pthread, dl, m)
#   target_link_libraries(app PRIVATE ri::ri_shared)  # libri.so
#
# Both carry include/ri.h and the header-only C++17 wrapper include/ri.hpp.
# Relocatable: paths are found from this file's location.
get_filename_component(_ri_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)

include(CMakeFindDependencyMacro)
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_dependency(Threads)

if(NOT TARGET ri::ri)
  add_library(ri::ri STATIC IMPORTED)
  set_target_properties(ri::ri PROPERTIES
    IMPORTED_LOCATION "${_ri_prefix}/lib/libri.a"
    IMPORTED_LINK_INTERFACE_LANGUAGES "C"
    INTERFACE_INCLUDE_DIRECTORIES "${_ri_prefix}/include"
    # What the Rust standard library in libri.a needs on Linux
    # (rustc --print native-static-libs).
    INTERFACE_LINK_LIBRARIES "Threads::Threads;${CMAKE_DL_LIBS};m")
endif()

if(NOT TARGET ri::ri_shared AND EXISTS "${_ri_prefix}/lib/libri.so")
  add_library(ri::ri_shared SHARED IMPORTED)
  set_target_properties(ri::ri_shared PROPERTIES
    IMPORTED_LOCATION "${_ri_prefix}/lib/libri.so"
    IMPORTED_NO_SONAME TRUE
    INTERFACE_INCLUDE_DIRECTORIES "${_ri_prefix}/include")
endif()

unset(_ri_prefix)
set(ri_FOUND TRUE)
