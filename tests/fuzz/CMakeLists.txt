# libFuzzer targets (SUBFLOW_FUZZ; cmake/fuzzing.cmake instruments the whole build). Each is an
# executable taking libFuzzer's flags and corpus folders; scripts/fuzz runs them for a while.
# CTest runs each once over its seed corpus (tests/fuzz/README.md), so a seed or a recorded
# crash that stops passing fails the sanitizer suite like any other test.

function(subflow_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES;SEEDS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBRARIES})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  # -runs=0: execute the given inputs, no fuzzing. The first folder is where libFuzzer would
  # add new inputs: an empty scratch folder, so the source tree is never written.
  set(scratch ${PROJECT_BINARY_DIR}/fuzz/ctest-${name})
  file(MAKE_DIRECTORY ${scratch})
  add_test(NAME fuzz.${name} COMMAND ${name} -runs=0 -close_fd_mask=1 ${scratch} ${ARG_SEEDS})
  set_tests_properties(fuzz.${name} PROPERTIES TIMEOUT 120 LABELS fuzz)
endfunction()

set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

subflow_fuzz_target(fuzz_job SOURCES fuzz_job.cpp LIBRARIES subflow_api
                    SEEDS ${corpus}/job ${PROJECT_SOURCE_DIR}/tests/conformance/cases ${PROJECT_SOURCE_DIR}/examples)
subflow_fuzz_target(fuzz_obj SOURCES fuzz_obj.cpp LIBRARIES subflow_engine SEEDS ${corpus}/obj)
subflow_fuzz_target(fuzz_http SOURCES fuzz_http.cpp loopback_client.cpp LIBRARIES subflow_server
                    SEEDS ${corpus}/http)
