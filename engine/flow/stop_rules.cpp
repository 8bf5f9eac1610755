#include "engine/flow/stop_rules.h"

#include <algorithm>
#include <sstream>

namespace subflow {
namespace {

double extent(const Points& X) {
  if (X.rows() == 0) return 0;
  return (X.colwise().maxCoeff() - X.colwise().minCoeff()).norm();
}

}  // namespace

double resolvable_displacement(const Points& X) {
  const double distance = X.rows() ? X.rowwise().norm().maxCoeff() : 0.0;
  return 1e-13 * (extent(X) + distance);
}

double probe_time_step(FlowType type, const Points& X) {
  const double L = std::max(extent(X), 1e-300);
  return type == FlowType::Willmore ? 1e-3 * L * L * L * L : 1e-2 * L * L;
}

bool InstabilityWatch::unstable_after(double energy, double displacement) {
  ++steps_;
  bool unstable = false;
  if (steps_ >= 2) {
    rising_ = energy > last_energy_ && displacement > last_displacement_ ? rising_ + 1 : 0;
    unstable = rising_ >= kRisingSteps && displacement >= kGrowth * smallest_;
  }
  smallest_ = steps_ == 1 ? displacement : std::min(smallest_, displacement);
  last_energy_ = energy;
  last_displacement_ = displacement;
  return unstable;
}

std::string InstabilityWatch::describe() const {
  std::ostringstream out;
  out << "the flow is unstable at this time step: its energy rose on " << rising_ << " consecutive steps (to "
      << last_energy_ << ") while its steps grew from " << smallest_ << " to " << last_displacement_
      << "; reduce time_step";
  return out.str();
}

}  // namespace subflow
