# CMake package config of the shearcell C ABI, installed by ffi/install.sh as
# PREFIX/lib/cmake/shearcell/shearcellConfig.cmake (relocatable: the prefix is found from
# this file's place). In a CMake project:
#   find_package(shearcell 0.1 REQUIRED)            # CMAKE_PREFIX_PATH=PREFIX
#   target_link_libraries(app PRIVATE shearcell::shearcell)         # the shared library
#   target_link_libraries(app PRIVATE shearcell::shearcell_static)  # the static one
# Both targets carry the include directory (shearcell.h, shearcell.hpp, shearcell.f90);
# the static one also the system libraries the Rust runtime needs (m, pthread, dl).
get_filename_component(_shearcell_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
set(shearcell_INCLUDE_DIR "${_shearcell_prefix}/include")
if(NOT TARGET shearcell::shearcell)
  add_library(shearcell::shearcell SHARED IMPORTED)
  set_target_properties(shearcell::shearcell PROPERTIES
    IMPORTED_LOCATION "${_shearcell_prefix}/lib/libshearcell.so"
    INTERFACE_INCLUDE_DIRECTORIES "${shearcell_INCLUDE_DIR}")
endif()
if(NOT TARGET shearcell::shearcell_static)
  add_library(shearcell::shearcell_static STATIC IMPORTED)
  set_target_properties(shearcell::shearcell_static PROPERTIES
    IMPORTED_LOCATION "${_shearcell_prefix}/lib/libshearcell.a"
    INTERFACE_INCLUDE_DIRECTORIES "${shearcell_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "m;pthread;dl")
endif()
set(shearcell_FOUND TRUE)
unset(_shearcell_prefix)
