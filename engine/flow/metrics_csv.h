#pragma once
// The metrics history as CSV (API.md "Offline use" --metrics, GET /v1/jobs/{id}/metrics?format=csv):
// a header of the metrics event's keys, nested keys joined by '.', then one row per StepMetrics.

#include <iosfwd>
#include <string>
#include <vector>

#include "engine/flow/flow_run.h"

namespace subflow {

/// The CSV header line (no newline).
std::string metrics_csv_header();
/// One row (no newline); an absent volume is an empty field.
std::string metrics_csv_row(const StepMetrics& m);
/// Header and rows, newline-terminated.
void write_metrics_csv(std::ostream& out, const std::vector<StepMetrics>& rows);

}  // namespace subflow
