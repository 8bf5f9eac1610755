#include "engine/flow/metrics_csv.h"

#include <charconv>
#include <ostream>

namespace subflow {
namespace {

std::string number(double x) {
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x);  // shortest round-trip form
  return ec == std::errc() ? std::string(buf, end) : std::string("nan");
}

}  // namespace

std::string metrics_csv_header() {
  return "step,time,time_step,area,willmore_energy,max_abs_mean_curvature,volume,max_displacement,"
         "solver.iterations,solver.residual,seconds.assemble,seconds.solve,seconds.regularize,seconds.step,"
         "quadrature_level";
}

std::string metrics_csv_row(const StepMetrics& m) {
  std::string r = std::to_string(m.step);
  for (double x : {m.time, m.time_step, m.area, m.willmore_energy, m.max_abs_mean_curvature}) r += "," + number(x);
  r += "," + (m.volume ? number(*m.volume) : std::string());
  r += "," + number(m.max_displacement) + "," + std::to_string(m.solver_iterations) + "," + number(m.solver_residual);
  for (double x : {m.seconds_assemble, m.seconds_solve, m.seconds_regularize, m.seconds_step}) r += "," + number(x);
  r += "," + std::to_string(m.quadrature_level);
  return r;
}

void write_metrics_csv(std::ostream& out, const std::vector<StepMetrics>& rows) {
  out << metrics_csv_header() << "\n";
  for (const StepMetrics& m : rows) out << metrics_csv_row(m) << "\n";
}

}  // namespace subflow
