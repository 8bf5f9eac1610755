# The executable. For now `subflow run` (offline jobs); `subflow serve` comes with the service.
file(GLOB SUBFLOW_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(subflow ${SUBFLOW_SERVER_SOURCES})
target_link_libraries(subflow PRIVATE subflow_api subflow_engine)
set_target_properties(subflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(subflow PRIVATE SUBFLOW_VERSION="${PROJECT_VERSION}")
