#pragma once
// The job format (API.md "Job request"; machine-readable in proto-schemas/job.schema.json):
// the typed job, its strict JSON parser and its normalised JSON form. Shared by the service
// (POST /v1/jobs) and the offline tool (`subflow run JOB.json`), so both accept exactly the
// same documents and refuse the rest with the same problem details.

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
/// geometry (the pointer names the face, vertex, curve vertex or co-normal list). All schema
/// violations are reported before any geometry problem.
Job parse_job(const nlohmann::json& body);

/// Parses `text` as JSON, then as a job (parse_job). Throws ProblemError: 400 malformed-json
/// with the parser's byte position for text that is not JSON; a duplicate member name is a 400
/// invalid-job (the document would be ambiguous); so is a number too large for a double,
/// wherever it stands (not an I-JSON number, RFC 7493 §2.2; JSON Schema validators such as ajv
/// refuse it too), with the pointer of the number.
Job parse_job_text(std::string_view text);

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
