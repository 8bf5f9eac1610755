#pragma once
// The job format (API.md "Job request"; machine-readable in proto-schemas/job.schema.json):
// the typed job, its strict JSON parser and its normalised JSON form. Shared by the service
// (POST /v1/jobs) and the offline tool (`subflow run JOB.json`), so both accept exactly the
// same documents and refuse the rest with the same problem details.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/problem.h"
#include "engine/flow/flow_options.h"
#include "engine/io/output_options.h"
#include "engine/mesh/control_mesh.h"

namespace subflow {

/// One design job: what to evolve, how, and what to return.
struct Job {
  std::string name;  // free text, <= 200 characters
  ControlMesh mesh;  // with curves, corners and co-normals; validated by build_topology
  FlowOptions flow;
  OutputOptions output;
};

/// What a job document may hold (API.md "Limits"; `subflow serve` flags): bounds on what one
/// request can make the service build. Depth is checked while parsing, before the document is
/// built; sizes before the mesh is. Beyond a bound the job is refused with 400 invalid-job
/// (depth) or 422 limit-exceeded at the member that is too large.
struct JobLimits {
  std::size_t max_depth = 32;        // nesting of arrays and objects (a job needs 5)
  std::size_t max_vertices = 200000; // control vertices (the seed's largest model has 23,700)
  std::size_t max_faces = 200000;    // control faces
  std::size_t max_curves = 10000;    // entries of `curves`
  /// The parsed document's estimated size in memory (a value costs 16 bytes and more, so a
  /// body of small numbers grows about 20x): a mesh at the vertex and face limits needs ~40 MiB.
  std::size_t max_document_bytes = 96u << 20;

  /// The offline tool's bounds: depth only (a model is as large as the machine allows).
  static JobLimits offline() {
    JobLimits l;
    l.max_vertices = l.max_faces = l.max_curves = l.max_document_bytes = SIZE_MAX;
    return l;
  }
};

/// \brief Parses and validates a job request body.
///
/// Two passes. The schema pass checks the document against proto-schemas/job.schema.json by
/// hand: unknown members at any object level, types (integers where integers), ranges, enums,
/// `mesh` with exactly one of {vertices + faces} or {obj}. Every optional field absent gets the
/// default of the engine structs (FlowOptions, RegularizationOptions, OutputOptions); a missing
/// `flow` is `type: none`. Then the geometry pass runs build_topology() on the mesh, so a
/// returned Job always has a usable mesh.
///
/// Throws ProblemError: 400 invalid-job for schema violations, 422 unusable-geometry for
/// geometry (the pointer names the face, vertex, curve vertex or co-normal list), 422
/// limit-exceeded beyond `limits`. Schema violations are reported before any geometry problem,
/// and all of them (up to 50) at once: the first as the problem's detail and pointer, every one
/// in its `errors` list when there are several.
Job parse_job(const nlohmann::json& body, const JobLimits& limits = {});

/// Parses `text` as JSON, then as a job (parse_job). Throws ProblemError: 400 malformed-json
/// with the parser's byte position for text that is not JSON; a duplicate member name is a 400
/// invalid-job (the document would be ambiguous); so is a number too large for a double,
/// wherever it stands (not an I-JSON number, RFC 7493 §2.2; JSON Schema validators such as ajv
/// refuse it too), with the pointer of the number.
Job parse_job_text(std::string_view text, const JobLimits& limits = {});

/// The normalised job: every field present with its value or default, the mesh as
/// vertices + faces (also when it came as OBJ text), `quadrature_level` only when set.
/// parse_job(job_to_json(j)) reproduces j. Used for glTF asset.extras and the status resource.
nlohmann::json job_to_json(const Job& job);

/// The member names parse_job accepts in each object of the job format, keyed by the
/// object's JSON pointer with "*" for an array index: "" (top level), "/mesh", "/curves/*",
/// "/flow", "/flow/regularization", "/output". The parser rejects every other name; the
/// schema drift test checks proto-schemas/job.schema.json against this table.
const std::map<std::string, std::vector<std::string>>& job_object_fields();

// Names of the enum values as they appear in the job format.
std::string_view to_string(FlowType type);
std::string_view to_string(StopRule rule);
std::string_view to_string(OutputFormat format);
std::string_view to_string(SurfaceKind surface);
/// The value with that name, or nullopt (also for the result query `format=`, `surface=` and
/// the command line's --surface).
std::optional<FlowType> flow_type_from_string(std::string_view name);
std::optional<StopRule> stop_rule_from_string(std::string_view name);
std::optional<OutputFormat> output_format_from_string(std::string_view name);
std::optional<SurfaceKind> surface_kind_from_string(std::string_view name);

}  // namespace subflow
