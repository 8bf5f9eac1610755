# The executable: `subflow run` (offline jobs) and `subflow serve` (the HTTP service). Everything
# but main.cpp is the library subflow_server, which the integration tests link too.
find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

# proto-schemas/ compiled in, served as /openapi.yaml and /v1/schemas/{name}.
file(GLOB SUBFLOW_DOCUMENTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/proto-schemas/*.json ${PROJECT_SOURCE_DIR}/proto-schemas/*.yaml)
set(SUBFLOW_DOCUMENTS_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_documents.cpp)
add_custom_command(
  OUTPUT ${SUBFLOW_DOCUMENTS_CPP}
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/proto-schemas -DOUT=${SUBFLOW_DOCUMENTS_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_documents.cmake
  DEPENDS ${SUBFLOW_DOCUMENTS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_documents.cmake
  COMMENT "Embedding proto-schemas/"
  VERBATIM)

file(GLOB SUBFLOW_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM SUBFLOW_SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(subflow_server STATIC ${SUBFLOW_SERVER_SOURCES} ${SUBFLOW_DOCUMENTS_CPP})
target_include_directories(subflow_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(subflow_server PUBLIC subflow_api subflow_engine Boost::headers Boost::system spdlog::spdlog Threads::Threads)
target_compile_definitions(subflow_server PRIVATE SUBFLOW_VERSION="${PROJECT_VERSION}"
                                                   SUBFLOW_DEFAULT_WEB_ROOT="${PROJECT_SOURCE_DIR}/web/dist")

add_executable(subflow main.cpp)
target_link_libraries(subflow PRIVATE subflow_server)
set_target_properties(subflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(subflow PRIVATE SUBFLOW_VERSION="${PROJECT_VERSION}")
