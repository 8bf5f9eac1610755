cmake_minimum_required(VERSION 3.20)
project(subflow VERSION 0.1.0 LANGUAGES CXX)

# Subflow: hybrid subdivision surface design with geometric PDEs
# (Pan, Xu & Zhang, CAD 2014). See README.md for the two entry commands.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(SUBFLOW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SUBFLOW_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SUBFLOW_BUILD_BENCH "Build the benchmarks" ON)

option(SUBFLOW_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; implies SUBFLOW_SANITIZE)" OFF)

add_compile_options(-Wall -Wextra)
if(SUBFLOW_FUZZ)
  include(cmake/fuzzing.cmake)
endif()
if(SUBFLOW_SANITIZE OR SUBFLOW_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)

add_subdirectory(engine)
add_subdirectory(api)
add_subdirectory(server)

if(SUBFLOW_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SUBFLOW_BUILD_BENCH)
  add_subdirectory(bench)
endif()
