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
target_compile_options(subflow_engine PRIVATE -fvect-cost-model=cheap)
