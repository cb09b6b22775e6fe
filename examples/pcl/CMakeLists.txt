# An example downstream project: PCL reads a PCD file, ri maps its roughness.
#
#   cmake -S examples/pcl -B build/pcl -DCMAKE_PREFIX_PATH=<where ri is installed>
#   cmake --build build/pcl
#   build/pcl/ri_pcl_roughest cloud.pcd 0.2 0.09 10
#
# `make test-pcl` builds and runs it against a freshly installed ri (ffi/install.sh).
cmake_minimum_required(VERSION 3.16)
project(ri_pcl_example LANGUAGES C CXX)

find_package(ri 0.1 REQUIRED CONFIG)         # lib/cmake/ri/riConfig.cmake
find_package(PCL 1.10 REQUIRED COMPONENTS common io)

add_executable(ri_pcl_roughest roughest.cpp)
set_target_properties(ri_pcl_roughest PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
                                                 CXX_EXTENSIONS OFF)
target_compile_options(ri_pcl_roughest PRIVATE -Wall -Wextra -Werror)
# PCL's headers are not held to this project's -Werror.
target_include_directories(ri_pcl_roughest SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(ri_pcl_roughest PRIVATE ${PCL_DEFINITIONS})
# ri::ri is the static libri.a; ri::ri_shared links libri.so.0 instead.
target_link_libraries(ri_pcl_roughest PRIVATE ri::ri ${PCL_LIBRARIES})
