// Inputs fuzz_obj (tests/fuzz) found to break read_obj(), as readable cases: each must be
// refused with an InvalidInputError, not crash or invoke undefined behaviour (these run under
// the sanitizers in scripts/test --sanitize). The raw inputs are in tests/fuzz/corpus/obj/.

#include <gtest/gtest.h>

#include <string>

#include "engine/core/errors.h"
#include "engine/io/obj.h"

namespace subflow {
namespace {

std::string refusal(const std::string& text) {
  try {
    (void)read_obj(text);
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "accepted";
}

// -idx overflowed (UBSan: "negation of -9223372036854775808 cannot be represented").
TEST(ObjFuzzRegressions, MostNegativeRelativeIndexIsOutOfRange) {
  const std::string detail = refusal("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775808\n");
  EXPECT_NE(detail.find("line 4: relative vertex index -9223372036854775808 is out of range"), std::string::npos)
      << detail;
}

}  // namespace
}  // namespace subflow
