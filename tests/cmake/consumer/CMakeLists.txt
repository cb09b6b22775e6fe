# A downstream project: finds an installed ri through its package config
# (lib/cmake/ri/riConfig.cmake) and links the C and C++ APIs. Built by tests/c/run.sh
# with -DCMAKE_PREFIX_PATH=<install prefix>.
cmake_minimum_required(VERSION 3.16)
project(ri_consumer LANGUAGES C CXX)

find_package(ri 0.1 REQUIRED CONFIG)

add_executable(consumer_c main.c)
set_target_properties(consumer_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(consumer_c PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(consumer_c PRIVATE ri::ri)

add_executable(consumer_cpp main.cpp)
set_target_properties(consumer_cpp PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_compile_options(consumer_cpp PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(consumer_cpp PRIVATE ri::ri_shared)
