# Conformance of the code with proto-schemas/, judged by an independent JSON Schema 2020-12
# validator (npm ajv-cli, installed into scripts/node_modules by scripts/setup):
# - conformance.job_schema: the C++ parser and ajv give the same verdict on every job request
#   in cases/ (valid-*, invalid-* = 400, invalid-geometry-* = schema-valid but 422);
# - conformance.documents: the status, metrics and problem documents the code emits validate
#   against their schemas;
# - conformance.openapi: openapi.yaml parses and every $ref in it resolves.
add_executable(subflow_conformance_verdicts verdicts.cpp)
target_link_libraries(subflow_conformance_verdicts PRIVATE subflow_api)
add_executable(subflow_conformance_samples samples.cpp)
target_link_libraries(subflow_conformance_samples PRIVATE subflow_api)

find_program(NODE_PROGRAM node)
if(NODE_PROGRAM)
  add_test(NAME conformance.job_schema
           COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/compare.mjs $<TARGET_FILE:subflow_conformance_verdicts>)
  add_test(NAME conformance.documents
           COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/documents.mjs $<TARGET_FILE:subflow_conformance_samples>
                   ${PROJECT_BINARY_DIR}/test-output/conformance)
  add_test(NAME conformance.openapi COMMAND ${NODE_PROGRAM} ${CMAKE_CURRENT_SOURCE_DIR}/openapi.mjs)
  set_tests_properties(conformance.job_schema conformance.documents conformance.openapi PROPERTIES TIMEOUT 120)
endif()
