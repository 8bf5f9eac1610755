#pragma once
// The files of proto-schemas/ compiled into the binary (server/embed_documents.cmake), so the
// service serves /openapi.yaml and /v1/schemas/* from wherever it runs (e.g. a container).

#include <map>
#include <string>

namespace subflow {

/// File name ("openapi.yaml", "job.schema.json", ...) → contents.
const std::map<std::string, std::string>& embedded_documents();

}  // namespace subflow
