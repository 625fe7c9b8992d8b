# A small CMake project that finds the installed shearcell package (the CI's check of the
# package config): cmake -S c_examples/cmake -B build -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.16)
project(shearcell_cmake_example C)
find_package(shearcell 0.1 REQUIRED)
add_executable(minimal_shared minimal.c)
target_link_libraries(minimal_shared PRIVATE shearcell::shearcell)
add_executable(minimal_static minimal.c)
target_link_libraries(minimal_static PRIVATE shearcell::shearcell_static)
