#pragma once
// Typed failures of the engine (pmp-library style): never a silent result.

#include <stdexcept>
#include <string>

namespace subflow {

/// Input that cannot be used: names the offending element with a JSON pointer into the
/// job format (e.g. "/mesh/faces/17", "/curves/2/vertices/3") and says why.
class InvalidInputError : public std::runtime_error {
 public:
  InvalidInputError(std::string pointer, const std::string& detail)
      : std::runtime_error(detail), pointer_(std::move(pointer)) {}
  const std::string& pointer() const { return pointer_; }

 private:
  std::string pointer_;
};

/// A problem too large for a solver's resource limit (e.g. the memory of a direct factorisation).
class CapacityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A numerical failure: singular system, solver breakdown, NaN, divergence.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace subflow
