# SUBFLOW_FUZZ: libFuzzer is part of clang's runtime (Debian: clang-14 + libclang-rt-14-dev),
# so the whole build is clang. Every object gets the fuzzer's coverage instrumentation
# (-fsanitize=fuzzer-no-link: edge counters and comparison hooks, without libFuzzer's main),
# so the same build dir serves the sanitizer test suite and tests/fuzz; only the fuzz
# executables link libFuzzer itself (tests/fuzz/CMakeLists.txt). The test executables get the
# hooks' weak defaults from the ASan runtime, so they run as usual.

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SUBFLOW_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: configure a fresh "
                      "build dir with -DCMAKE_CXX_COMPILER=clang++-14 (Debian: clang-14 libclang-rt-14-dev), "
                      "as scripts/build --sanitize does")
endif()

# A clang without its runtime package compiles but cannot link -fsanitize=fuzzer: say so here,
# not at the first link.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS -fsanitize=fuzzer,address,undefined)
set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer,address,undefined)
check_cxx_source_compiles([=[
#include <cstddef>
#include <cstdint>
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
]=] SUBFLOW_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT SUBFLOW_HAVE_LIBFUZZER)
  message(FATAL_ERROR "SUBFLOW_FUZZ: ${CMAKE_CXX_COMPILER} cannot link -fsanitize=fuzzer,address,undefined: "
                      "install clang's runtime (Debian: libclang-rt-14-dev; run scripts/setup)")
endif()

add_compile_options(-fsanitize=fuzzer-no-link)
