# The API layer: job types, JSON (de)serialisation and validation. HTTP-agnostic.
file(GLOB_RECURSE SUBFLOW_API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(subflow_api STATIC ${SUBFLOW_API_SOURCES})
target_include_directories(subflow_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(subflow_api PUBLIC subflow_engine nlohmann_json::nlohmann_json)
