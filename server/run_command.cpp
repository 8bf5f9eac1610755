#include "server/run_command.h"

#include <charconv>
#include <chrono>
#include <fstream>
#include <iostream>
#include <algorithm>
#include <optional>
#include <thread>
#include <string>

#include <unistd.h>

#include "api/job.h"
#include "api/job_result.h"
#include "engine/core/errors.h"
#include "engine/fem/vertex_curvature.h"
#include "engine/flow/flow_run.h"
#include "engine/flow/metrics_csv.h"
#include "engine/io/gltf.h"
#include "engine/io/read_file.h"
#include "engine/mesh/build_topology.h"
#include "engine/subdivision/tessellation.h"

namespace subflow {
namespace {

constexpr std::string_view kUsage =
    "usage: subflow run JOB.json [-o OUT.(glb|gltf|obj)] [--metrics OUT.csv] [--level N] [--surface limit|control]\n"
    "                  [--threads N]\n"
    "  Reads a design job (API.md, proto-schemas/job.schema.json), runs it and writes the surface.\n"
    "  -o OUT         output file; its extension picks the format (default: the job's name and\n"
    "                 output.format, in the current folder)\n"
    "  --metrics CSV  write the metrics of every iteration as CSV (step 0 = the input surface,\n"
    "                 last row = the result re-evaluated one quadrature level finer)\n"
    "  --level N      limit tessellation depth 0..6 (default: the job's output.level)\n"
    "  --surface S    limit (the exact limit surface) or control (the control mesh)\n"
    "  --threads N    threads for the knot geometry and assembly of each step\n"
    "                 (default: the machine's cores; the linear solves use one)\n";

struct RunArguments {
  std::string job_path, out_path, metrics_path;
  std::optional<int> level;
  std::optional<SurfaceKind> surface;
  std::optional<int> threads;
};

/// Parses the arguments; on error writes a message to err and returns nullopt.
std::optional<RunArguments> parse_arguments(std::span<const std::string_view> args, std::ostream& err) {
  RunArguments a;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    auto value = [&]() -> std::optional<std::string_view> {
      if (i + 1 >= args.size()) {
        err << "subflow run: " << arg << " needs a value\n";
        return std::nullopt;
      }
      return args[++i];
    };
    if (arg == "-o" || arg == "--output") {
      const auto v = value();
      if (!v) return std::nullopt;
      a.out_path = *v;
    } else if (arg == "--metrics") {
      const auto v = value();
      if (!v) return std::nullopt;
      a.metrics_path = *v;
    } else if (arg == "--level") {
      const auto v = value();
      if (!v) return std::nullopt;
      int level = -1;
      const auto [p, ec] = std::from_chars(v->data(), v->data() + v->size(), level);
      if (ec != std::errc() || p != v->data() + v->size() || level < 0 || level > 6) {
        err << "subflow run: --level takes a whole number from 0 to 6, not '" << *v << "'\n";
        return std::nullopt;
      }
      a.level = level;
    } else if (arg == "--threads") {
      const auto v = value();
      if (!v) return std::nullopt;
      int threads = 0;
      const auto [p, ec] = std::from_chars(v->data(), v->data() + v->size(), threads);
      if (ec != std::errc() || p != v->data() + v->size() || threads < 1 || threads > 256) {
        err << "subflow run: --threads takes a whole number from 1 to 256, not '" << *v << "'\n";
        return std::nullopt;
      }
      a.threads = threads;
    } else if (arg == "--surface") {
      const auto v = value();
      if (!v) return std::nullopt;
      a.surface = surface_kind_from_string(*v);
      if (!a.surface) {
        err << "subflow run: --surface is limit or control, not '" << *v << "'\n";
        return std::nullopt;
      }
    } else if (!arg.empty() && arg[0] == '-') {
      err << "subflow run: unknown option " << arg << "\n" << kUsage;
      return std::nullopt;
    } else if (a.job_path.empty()) {
      a.job_path = arg;
    } else {
      err << "subflow run: one job file only (got '" << a.job_path << "' and '" << arg << "')\n";
      return std::nullopt;
    }
  }
  if (a.job_path.empty()) {
    err << kUsage;
    return std::nullopt;
  }
  return a;
}

/// A file name from the job's name: letters, digits, '-', '_' and '.' kept, others as '-'.
std::string file_stem(const std::string& name) {
  std::string stem;
  for (char c : name) stem += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '-';
  return stem.empty() ? "subflow-result" : stem;
}

}  // namespace

int run_command(std::span<const std::string_view> args, std::ostream& out, std::ostream& err) {
  const auto arguments = parse_arguments(args, err);
  if (!arguments) return 2;
  Job job;
  try {
    job = parse_job_text(read_file(arguments->job_path), JobLimits::offline());
  } catch (const ProblemError& e) {
    err << "subflow run: " << arguments->job_path << ": " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    err << "subflow run: " << e.what() << "\n";
    return 2;
  }
  if (arguments->level) job.output.level = *arguments->level;
  if (arguments->surface) job.output.surface = *arguments->surface;
  const std::string out_path = !arguments->out_path.empty()
                                   ? arguments->out_path
                                   : file_stem(job.name) + "." + extension(job.output.format);
  try {
    format_from_extension(out_path);  // refuse a bad extension before any work
    const auto start = std::chrono::steady_clock::now();
    const Topology topology = build_topology(job.mesh);
    const bool terminal = isatty(fileno(stdout)) != 0;
    FlowContext context;
    context.threads = arguments->threads.value_or(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
    context.observer = [&](const StepMetrics& m) {
      if (job.flow.type == FlowType::None) return;
      out << "step " << m.step;
      if (terminal) out << "/" << job.flow.max_steps;
      out << "  t=" << m.time << "  area=" << m.area << "  W=" << m.willmore_energy << "  max|H|=" << m.max_abs_mean_curvature;
      if (m.volume) out << "  volume=" << *m.volume;
      out << "  disp=" << m.max_displacement << "  k=" << m.quadrature_level << "  (" << m.seconds_step * 1e3 << " ms)\n";
      out.flush();
    };
    const FlowResult result = run_flow(topology, job.mesh.positions, job.mesh.curves, job.flow, context);
    if (!arguments->metrics_path.empty()) {
      std::ofstream csv(arguments->metrics_path);
      write_metrics_csv(csv, result.history);
      if (!csv) throw std::runtime_error("cannot write " + arguments->metrics_path);
    }
    if (result.stop == StopReason::Diverged || result.stop == StopReason::Collapsed) {
      err << "subflow run: the flow " << to_string(result.stop) << ": " << result.message << "\n";
      return 4;
    }
    const Tessellation surface = result_surface(topology, result.X, job.output.surface, job.output.level);
    const SurfaceMetrics& f = result.final_metrics;
    GltfOptions options{job.name, result_extras(job, result)};
    write_surface_file(out_path, surface, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (job.flow.type != FlowType::None)
      out << "subflow: " << to_string(result.stop) << ": " << result.message << "; area " << f.area << ", W " << f.willmore_energy
          << " (quadrature level " << f.quadrature_level << ")\n";
    out << "subflow: " << (job.output.surface == SurfaceKind::Limit ? "limit surface" : "control mesh");
    if (job.output.surface == SurfaceKind::Limit) out << " at level " << job.output.level;
    out << ": " << surface.num_vertices() << " vertices, " << surface.num_triangles() << " triangles, "
        << surface.num_quads() << " quads (" << seconds << " s)\n";
    out << "wrote " << out_path << "\n";
    return 0;
  } catch (const InvalidInputError& e) {
    err << "subflow run: " << e.pointer() << ": " << e.what() << "\n";
    return 3;
  } catch (const std::invalid_argument& e) {
    err << "subflow run: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "subflow run: failed: " << e.what() << "\n";
    return 4;
  }
}

}  // namespace subflow
