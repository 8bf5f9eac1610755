find_package(GTest REQUIRED)
include(GoogleTest)

# Shared corpus of named test meshes, used by every suite.
file(GLOB SUBFLOW_CORPUS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/*.cpp)
add_library(subflow_corpus STATIC ${SUBFLOW_CORPUS_SOURCES})
target_include_directories(subflow_corpus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(subflow_corpus PUBLIC subflow_engine)

# Where tests find the shipped examples and write scratch files.
set(SUBFLOW_TEST_DEFINES
  SUBFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SUBFLOW_BINARY_DIR="${PROJECT_BINARY_DIR}")

file(GLOB_RECURSE SUBFLOW_ENGINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*_test.cpp)
add_executable(subflow_engine_tests ${SUBFLOW_ENGINE_TESTS})
target_link_libraries(subflow_engine_tests PRIVATE subflow_corpus subflow_engine GTest::gtest GTest::gtest_main)
target_compile_definitions(subflow_engine_tests PRIVATE ${SUBFLOW_TEST_DEFINES})
gtest_discover_tests(subflow_engine_tests DISCOVERY_TIMEOUT 60)

file(GLOB_RECURSE SUBFLOW_API_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*_test.cpp)
if(SUBFLOW_API_TESTS)
  add_executable(subflow_api_tests ${SUBFLOW_API_TESTS})
  target_link_libraries(subflow_api_tests PRIVATE subflow_corpus subflow_api GTest::gtest GTest::gtest_main)
  target_compile_definitions(subflow_api_tests PRIVATE ${SUBFLOW_TEST_DEFINES})
  gtest_discover_tests(subflow_api_tests DISCOVERY_TIMEOUT 60)
endif()

# OpenSubdiv as an independent oracle (test-only). Debian's CMake package files for
# OpenSubdiv are broken, so the library and headers are located directly.
find_path(OSD_INCLUDE_DIR opensubdiv/far/topologyRefiner.h)
find_library(OSD_CPU_LIBRARY osdCPU)
file(GLOB_RECURSE SUBFLOW_OSD_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/oracle/*_test.cpp)
if(OSD_INCLUDE_DIR AND OSD_CPU_LIBRARY AND SUBFLOW_OSD_TESTS)
  add_executable(subflow_oracle_tests ${SUBFLOW_OSD_TESTS})
  target_include_directories(subflow_oracle_tests PRIVATE ${OSD_INCLUDE_DIR})
  target_link_libraries(subflow_oracle_tests PRIVATE subflow_corpus subflow_engine ${OSD_CPU_LIBRARY} GTest::gtest GTest::gtest_main)
  target_compile_definitions(subflow_oracle_tests PRIVATE ${SUBFLOW_TEST_DEFINES})
  gtest_discover_tests(subflow_oracle_tests DISCOVERY_TIMEOUT 60)
elseif(SUBFLOW_OSD_TESTS)
  message(FATAL_ERROR "OpenSubdiv (libosd-dev) not found: run scripts/setup")
endif()

# End-to-end checks of the command-line tool and the glTF validator.
file(GLOB SUBFLOW_SCRIPT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(script ${SUBFLOW_SCRIPT_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${script} $<TARGET_FILE:subflow> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
endforeach()

# Integration tests of the HTTP service: the real server on an ephemeral loopback port.
file(GLOB_RECURSE SUBFLOW_SERVER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/server/*_test.cpp)
if(SUBFLOW_SERVER_TESTS)
  add_executable(subflow_server_tests ${SUBFLOW_SERVER_TESTS})
  target_link_libraries(subflow_server_tests PRIVATE subflow_server GTest::gtest GTest::gtest_main)
  target_compile_definitions(subflow_server_tests PRIVATE ${SUBFLOW_TEST_DEFINES})
  gtest_discover_tests(subflow_server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
endif()

# The smoke script drives the real binary with curl as a user would (scripts/smoke).
find_program(CURL_PROGRAM curl)
if(CURL_PROGRAM)
  add_test(NAME smoke.service COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/smoke $<TARGET_FILE:subflow> ${PROJECT_BINARY_DIR}/test-output/smoke)
  set_tests_properties(smoke.service PROPERTIES TIMEOUT 120)
endif()

# The code against proto-schemas/, judged by npm ajv-cli (tests/conformance/CMakeLists.txt).
add_subdirectory(conformance)

# What can be checked of docker/ without a Docker engine (scripts/lint-docker), with the built
# binary for its runtime libraries and settings; shellcheck on the scripts when it is installed
# (skipped otherwise).
add_test(NAME lint.docker COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/lint-docker $<TARGET_FILE:subflow>)
add_test(NAME lint.shell COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/lint-shell)
set_tests_properties(lint.docker lint.shell PROPERTIES TIMEOUT 120)
set_tests_properties(lint.shell PROPERTIES SKIP_RETURN_CODE 77)

# The web front-end in headless Chromium (tests/web/e2e.mjs): the real server serving web/dist,
# a job run from the page, the plot, the 3D view, the glb download. It needs node, Debian's
# chromium and the npm packages of web/ and scripts/ (all installed by scripts/setup) and the
# built front-end (scripts/build); without them it is reported as skipped, not failed, so a
# bare configure still works. RUN_SERIAL: a browser and a server on 2 cores keep to the 60 s bound.
find_program(NODE_PROGRAM node)
find_program(CHROMIUM_PROGRAM NAMES chromium chromium-browser PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT CHROMIUM_PROGRAM)
  find_program(CHROMIUM_PROGRAM NAMES chromium chromium-browser)
endif()
set(SUBFLOW_WEB_E2E_MISSING "")
if(NOT NODE_PROGRAM)
  list(APPEND SUBFLOW_WEB_E2E_MISSING "node")
endif()
if(NOT CHROMIUM_PROGRAM)
  list(APPEND SUBFLOW_WEB_E2E_MISSING "chromium")
endif()
if(NOT EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core)
  list(APPEND SUBFLOW_WEB_E2E_MISSING "web/node_modules (npm ci in web/)")
endif()
if(NOT EXISTS ${PROJECT_SOURCE_DIR}/scripts/node_modules/gltf-validator)
  list(APPEND SUBFLOW_WEB_E2E_MISSING "scripts/node_modules (npm ci in scripts/)")
endif()
if(SUBFLOW_WEB_E2E_MISSING)
  string(REPLACE ";" ", " missing "${SUBFLOW_WEB_E2E_MISSING}")
  message(WARNING "web.e2e will be skipped: missing ${missing}; run scripts/setup")
  add_test(NAME web.e2e COMMAND ${CMAKE_COMMAND} -E echo "web.e2e skipped: missing ${missing}; run scripts/setup")
  set_tests_properties(web.e2e PROPERTIES SKIP_REGULAR_EXPRESSION "skipped")
else()
  add_test(NAME web.e2e
           COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/tests/web/e2e.mjs $<TARGET_FILE:subflow>
                   --web-root ${PROJECT_SOURCE_DIR}/web/dist --out ${PROJECT_BINARY_DIR}/test-output/web-e2e)
  set_tests_properties(web.e2e PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE ENVIRONMENT "CHROMIUM=${CHROMIUM_PROGRAM}")
endif()

# libFuzzer targets (SUBFLOW_FUZZ, a clang sanitizer build; run them with scripts/fuzz).
if(SUBFLOW_FUZZ)
  add_subdirectory(fuzz)
endif()
