cmake_minimum_required(VERSION 3.25)
project(strapdown VERSION 0.1.0 LANGUAGES CXX)

# Release unless the caller says otherwise: the figures we publish come from optimised code.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra -Wpedantic -Werror)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(STRAPDOWN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(STRAPDOWN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Fuzzing (issue 6): libFuzzer needs clang (CC=clang CXX=clang++). Every object carries the
# coverage hooks and the sanitizers; tests/fuzz links the fuzz targets with -fsanitize=fuzzer.
option(STRAPDOWN_FUZZ "Build the libFuzzer targets (clang) with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(STRAPDOWN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "STRAPDOWN_FUZZ needs clang: configure with CC=clang CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every dependency is a Debian package (see README "Libraries").
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GeographicLib REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

enable_testing()

# One static library per folder: folder = class (or library) = file, e.g. libraries/can_codec/can_codec.cpp.
function(strapdown_library name)
  cmake_parse_arguments(ARG "" "" "DEPENDS" ${ARGN})
  add_library(${name} STATIC ${name}/${name}.cpp)
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC strapdown_interfaces ${ARG_DEPENDS})
endfunction()

add_subdirectory(interfaces)
add_subdirectory(tools/wmm_to_geographiclib)
add_subdirectory(libraries)
add_subdirectory(components)
add_subdirectory(executive)
add_subdirectory(topology)
add_subdirectory(platform)
add_subdirectory(tests)
add_subdirectory(tools/figures)
