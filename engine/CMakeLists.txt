# The engine: mesh + topology, hybrid subdivision, patches, file formats. No networking.
file(GLOB_RECURSE SUBFLOW_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(subflow_engine STATIC ${SUBFLOW_ENGINE_SOURCES})
target_include_directories(subflow_engine PUBLIC ${PROJECT_SOURCE_DIR})
# UMFPACK (SuiteSparse, Debian libsuitesparse-dev): the sparse LU of the Willmore systems.
find_path(UMFPACK_INCLUDE_DIR suitesparse/umfpack.h REQUIRED)
find_library(UMFPACK_LIBRARY umfpack REQUIRED)
target_include_directories(subflow_engine PRIVATE ${UMFPACK_INCLUDE_DIR})
find_package(Threads REQUIRED)  # engine/core/parallel.h
target_link_libraries(subflow_engine PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${UMFPACK_LIBRARY} Threads::Threads)
target_compile_definitions(subflow_engine PRIVATE SUBFLOW_VERSION="${PROJECT_VERSION}")
# GCC's -O2 vectorises only loops of known trip count; the element kernels run over supports of
# any size. The "cheap" cost model vectorises them without -O3's code growth.
# (A GCC option: clang, the sanitizer and fuzz build's compiler, warns about it.)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(subflow_engine PRIVATE -fvect-cost-model=cheap)
elseif(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # The Willmore kernel's lambdas pass 256-bit vectors within a target_clones function: GCC
  # inlines them into each clone, clang 14 compiles them once for the baseline and refuses the
  # call from the x86-64-v3 clone ("AVX vector return ... changes the ABI", an error). With
  # only -mavx it compiles but the v3 clone computes wrong sums (WillmoreElementMatrices
  # tests: errors of 4-14, at -O0 too; clang 14's target_clones("arch=x86-64-v3") is known to
  # be broken, llvm/llvm-project#55830); with the whole file for x86-64-v3 it is right. So the
  # baseline clone needs x86-64-v3 as well: fine for the machines running the sanitizer and
  # fuzz builds (any x86-64 with AVX2 and FMA; the v3 clone is the one that runs there).
  set_source_files_properties(flow/willmore_element.cpp PROPERTIES COMPILE_OPTIONS -march=x86-64-v3)
endif()
