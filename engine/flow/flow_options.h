#pragma once
// Options of a design job's flow, with the defaults documented in proto-schemas/job.schema.json
// (API.md "Job request", ENGINE.md §6–§7). The API layer fills this from JSON.

#include <optional>

namespace subflow {

enum class FlowType {
  None,           // evaluate the limit surface of the input, no evolution
  MeanCurvature,  // seed eq. (3)-(4): minimal surfaces
  Willmore,       // seed eq. (1)-(2): least bending, G1 co-normal control
};

enum class StopRule {
  Energy,        // relative energy decrease per unit time below tolerance (ENGINE.md §6)
  Displacement,  // the seed's rule: max_i |x_i(t+tau) - x_i(t)| < tolerance * tau
};

/// Tangential mesh regularisation (seed §4, ENGINE.md §7).
struct RegularizationOptions {
  bool enabled = false;     // off by default: it biases a flow's fixed point slightly (§7)
  int every = 1;            // run after every N flow steps
  double time_step = 0.2;   // dimensionless, 0.05-1
  int max_iterations = 10;  // per regularisation call
};

struct FlowOptions {
  FlowType type = FlowType::None;
  double time_step = 0.05;  // tau > 0; scale-dependent (MCF 0.05-1, Willmore 1e-4-1e-1)
  int max_steps = 200;      // >= 0
  double tolerance = 1e-5;  // threshold of the stop rule
  StopRule stop = StopRule::Energy;
  double quadrature_epsilon = 1e-4;      // choose k with h_k^4 < epsilon (seed eq. (7))
  std::optional<int> quadrature_level;   // k given directly, overrides epsilon
  RegularizationOptions regularization;
  /// Willmore only: after each step, every free control point moves within its tangent plane
  /// this fraction of the way back to the input's local layout (tangential_relaxation.h).
  /// 0 = off (default): it biases fixed points slightly. 0.05 keeps long runs and closed
  /// surfaces from drifting.
  double tangential_relaxation = 0;
};

}  // namespace subflow
