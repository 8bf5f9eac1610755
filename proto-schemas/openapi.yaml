openapi: 3.1.0
info:
  title: Subflow
  version: "1"
  summary: Freeform surface design with geometric PDEs on hybrid triangle/quad subdivision surfaces.
  description: |
    Subflow's HTTP service contract. Jobs are long-running resources (202 Accepted +
    Location); every error is RFC 9457 problem+json with a stable `type` per failure kind and, for
    request fields, a JSON `pointer`; live progress is Server-Sent Events with `Last-Event-ID`
    resume; results are glTF 2.0 or OBJ.

    Schemas are referenced by their `$id` (https://subflow.dev/schemas/NAME); the server serves
    each at `/v1/schemas/NAME`.

    Choices this document fixes where API.md is silent:
    - A job whose flow stops on max_steps or the per-job time limit has succeeded (stop_reason
      says which) and has a result; diverged or collapsed → failed with a `flow-failed` error;
      an engine refusal of an option → failed with `unsupported-option`.
    - A flow type the engine does not implement is refused at submit time with
      422 `unsupported-option` at /flow/type (the server asks the engine once per flow type).
    - Every GET operation also answers HEAD (the same status and headers, no body).
    - DELETE of a running job waits up to 2 s for it to stop and answers 200 with the final
      status, or 202 with the current status if it is still stopping.
    - Result of a failed or cancelled job: 409 `no-result`; of a deleted or expired one: 410.
    - The queue is bounded: when full, 503 `queue-full` with Retry-After; while shutting down,
      503 `shutting-down`.
    - Problem types (https://subflow.dev/problems/SLUG): malformed-json 400, invalid-job 400
      (every violation in `errors` when there are several), invalid-query 400 (member
      `parameter`; also for a parameter the route does not take, with a "did you mean"),
      bad-request 400 (unreadable HTTP, bad framing: Transfer-Encoding with Content-Length, a
      missing or repeated Host), unauthorized 401, not-found 404, method-not-allowed 405,
      result-not-ready 409, no-result 409, result-expired 410, payload-too-large 413,
      unsupported-media-type 415, unusable-geometry 422, unsupported-option 422,
      limit-exceeded 422 (the job is larger than the server's limits: mesh size, max_steps,
      estimated memory; `pointer` names the member), render-too-large 422 (member `parameter`:
      level), flow-failed 422 (in a job's error), rate-limited 429 (Retry-After),
      internal-error 500, not-implemented 501 (a Transfer-Encoding other than chunked),
      queue-full 503, render-queue-full 503, over-capacity 503 (connection limit),
      shutting-down 503.
    - Limits: every bound a client can reach is a `subflow serve` flag and is listed by
      GET /v1/info under `limits`.
    - With API keys (several allowed), a job belongs to the key that made it: another key's
      job answers 404 on every /v1/jobs/{id} route, and GET /v1/jobs lists the caller's own.
  license:
    name: Proprietary
    identifier: LicenseRef-Subflow
servers:
  - url: http://127.0.0.1:8080
security:
  - {}
  - bearer: []
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: Required on /v1 when the server runs with --api-key (SUBFLOW_API_KEY); health endpoints stay open.
  parameters:
    JobId:
      name: id
      in: path
      required: true
      description: The job id.
      schema: { type: string, pattern: "^[0-9a-f]{32}$" }
  headers:
    RetryAfter:
      description: Seconds after which to retry.
      schema: { type: integer, minimum: 1 }
    RequestId:
      description: The request id of the access log (the client's X-Request-Id if it sent one).
      schema: { type: string }
  responses:
    Problem:
      description: A problem (RFC 9457).
      content:
        application/problem+json:
          schema: { $ref: "https://subflow.dev/schemas/problem.schema.json" }
    NotFound:
      description: Unknown job id (problem type not-found).
      content:
        application/problem+json:
          schema: { $ref: "https://subflow.dev/schemas/problem.schema.json" }
    Unauthorized:
      description: Missing or wrong API key (problem type unauthorized).
      headers:
        WWW-Authenticate: { schema: { type: string } }
      content:
        application/problem+json:
          schema: { $ref: "https://subflow.dev/schemas/problem.schema.json" }
    Status:
      description: The job status resource.
      headers:
        X-Request-Id: { $ref: "#/components/headers/RequestId" }
      content:
        application/json:
          schema: { $ref: "https://subflow.dev/schemas/job-status.schema.json" }
paths:
  /v1/jobs:
    post:
      operationId: submitJob
      summary: Submit a design job.
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "https://subflow.dev/schemas/job.schema.json" }
      responses:
        "202":
          description: Accepted and queued; the body is the job status.
          headers:
            Location:
              description: /v1/jobs/{id}
              schema: { type: string }
          content:
            application/json:
              schema: { $ref: "https://subflow.dev/schemas/job-status.schema.json" }
        "400": { description: "malformed-json or invalid-job (with pointer)", $ref: "#/components/responses/Problem" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "413": { description: "payload-too-large: the body exceeds --max-body-bytes", $ref: "#/components/responses/Problem" }
        "415": { description: "unsupported-media-type: not application/json", $ref: "#/components/responses/Problem" }
        "422": { description: "unusable-geometry or unsupported-option (with pointer)", $ref: "#/components/responses/Problem" }
        "503":
          description: queue-full (with Retry-After) or shutting-down. Nothing already queued is lost.
          headers:
            Retry-After: { $ref: "#/components/headers/RetryAfter" }
          content:
            application/problem+json:
              schema: { $ref: "https://subflow.dev/schemas/problem.schema.json" }
    get:
      operationId: listJobs
      summary: Recent jobs, newest first.
      parameters:
        - { name: limit, in: query, description: "At most this many (default 50).", schema: { type: integer, minimum: 1, maximum: 1000, default: 50 } }
        - { name: state, in: query, description: "Only jobs in this state.", schema: { enum: [queued, running, succeeded, failed, cancelled] } }
      responses:
        "200":
          description: The jobs.
          content:
            application/json:
              schema:
                type: object
                required: [jobs]
                properties:
                  jobs:
                    type: array
                    items: { $ref: "https://subflow.dev/schemas/job-status.schema.json" }
        "400": { description: "invalid-query", $ref: "#/components/responses/Problem" }
        "401": { $ref: "#/components/responses/Unauthorized" }
  /v1/jobs/{id}:
    parameters: [{ $ref: "#/components/parameters/JobId" }]
    get:
      operationId: getJob
      summary: The job status.
      responses:
        "200": { $ref: "#/components/responses/Status" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
    delete:
      operationId: cancelJob
      summary: Cancel a queued or running job, or delete a finished job's result.
      description: Queued → removed and cancelled. Running → stops at the next iteration boundary (200 once stopped, 202 if still stopping after 2 s). Finished → the result is deleted (410 afterwards).
      responses:
        "200": { $ref: "#/components/responses/Status" }
        "202": { $ref: "#/components/responses/Status" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
  /v1/jobs/{id}/events:
    parameters: [{ $ref: "#/components/parameters/JobId" }]
    get:
      operationId: jobEvents
      summary: Live progress as Server-Sent Events.
      description: |
        The job's event log from the start (or after `Last-Event-ID`), then live events, then the
        stream closes after `done`. Each event has `id:` (1, 2, ... per job), `event:` and one JSON
        `data:` line: `state` {state, at}; `metrics` (metrics-event.schema.json); `done` (the final
        job status). Quiet streams get a `: keep-alive` comment every 15 s.
      parameters:
        - { name: Last-Event-ID, in: header, description: "Resume after this event id.", schema: { type: integer, minimum: 0 } }
        - { name: last_event_id, in: query, description: "The same, for clients that cannot set headers.", schema: { type: integer, minimum: 0 } }
      responses:
        "200":
          description: The stream.
          content:
            text/event-stream:
              schema: { type: string }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
  /v1/jobs/{id}/metrics:
    parameters: [{ $ref: "#/components/parameters/JobId" }]
    get:
      operationId: jobMetrics
      summary: The whole metrics history.
      parameters:
        - { name: format, in: query, description: "json (default) or csv.", schema: { enum: [json, csv], default: json } }
      responses:
        "200":
          description: Step 0, every iteration, and after the run the final row one quadrature level finer.
          content:
            application/json:
              schema: { type: array, items: { $ref: "https://subflow.dev/schemas/metrics-event.schema.json" } }
            text/csv:
              schema: { type: string }
        "400": { description: "invalid-query", $ref: "#/components/responses/Problem" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
  /v1/jobs/{id}/result:
    parameters: [{ $ref: "#/components/parameters/JobId" }]
    get:
      operationId: jobResult
      summary: The resulting surface (rendered on first request per format/surface/level, then kept).
      parameters:
        - { name: format, in: query, description: "Default: the job's output.format.", schema: { enum: [glb, gltf, obj] } }
        - { name: surface, in: query, description: "Default: the job's output.surface.", schema: { enum: [limit, control] } }
        - { name: level, in: query, description: "Limit tessellation depth; default the job's output.level.", schema: { type: integer, minimum: 0, maximum: 6 } }
      responses:
        "200":
          description: glTF binary, glTF JSON with an embedded buffer, or OBJ. glTF has separate triangle- and quad-patch primitives, normals, `_MEAN_CURVATURE`, and asset.extras with the job and final metrics.
          content:
            model/gltf-binary: { schema: { type: string, contentEncoding: binary } }
            model/gltf+json: { schema: { type: object } }
            model/obj: { schema: { type: string } }
        "400": { description: "invalid-query", $ref: "#/components/responses/Problem" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { description: "result-not-ready (queued or running) or no-result (failed, cancelled)", $ref: "#/components/responses/Problem" }
        "410": { description: "result-expired: deleted or past the result TTL", $ref: "#/components/responses/Problem" }
  /v1/info:
    get:
      operationId: info
      summary: Version, workers, available flows and limits.
      responses:
        "200":
          description: Server information.
          content:
            application/json:
              schema:
                type: object
                properties:
                  name: { type: string }
                  version: { type: string }
                  api_version: { const: v1 }
                  workers: { type: integer }
                  job_threads: { type: integer, description: "Threads each job's knot geometry and assembly use (subflow serve --job-threads)." }
                  flows: { type: array, items: { enum: [none, mean_curvature, willmore] } }
                  formats: { type: array, items: { enum: [glb, gltf, obj] } }
                  auth_required: { type: boolean }
                  limits:
                    type: object
                    description: >-
                      Every bound the server enforces (README "Limits"; each a subflow serve
                      flag): queue_capacity, max_body_bytes, job_time_limit_seconds,
                      result_ttl_seconds, basis_cache_bytes, finished_jobs_bytes,
                      finished_jobs_spill_bytes, job_metrics_memory_bytes, max_steps,
                      max_json_depth, max_vertices, max_faces, max_curves, max_document_bytes,
                      max_job_bytes, max_render_bytes, max_level, auth (none or api-keys), and the
                      server's own max_connections, rate_limit_per_second, rate_limit_burst,
                      render_threads, render_queue_capacity, render_cache_bytes,
                      idle_timeout_seconds, shutdown_grace_seconds.
                    additionalProperties: true
  /v1/schemas/{name}:
    get:
      operationId: schema
      summary: A file of proto-schemas/ (job, job-status, metrics-event, problem; with or without .schema.json).
      parameters:
        - { name: name, in: path, required: true, schema: { type: string } }
      responses:
        "200":
          description: The schema.
          content:
            application/schema+json: { schema: { type: object } }
        "404": { $ref: "#/components/responses/NotFound" }
  /healthz:
    get:
      operationId: healthz
      summary: The process is alive.
      security: [{}]
      responses:
        "200": { description: "{\"status\":\"ok\"}", content: { application/json: { schema: { type: object } } } }
  /readyz:
    get:
      operationId: readyz
      summary: Accepting work (503 shutting-down while stopping).
      security: [{}]
      responses:
        "200": { description: "{\"status\":\"ready\"}", content: { application/json: { schema: { type: object } } } }
        "503": { $ref: "#/components/responses/Problem" }
  /metrics:
    get:
      operationId: metrics
      summary: Prometheus text exposition.
      description: subflow_jobs{state}, subflow_queue_depth, subflow_workers_busy, subflow_basis_cache_{hits,misses,evictions}_total, subflow_basis_cache_{bytes,entries}, subflow_flow_step_seconds histogram, submission counters. No job ids as labels.
      security: [{}]
      responses:
        "200": { description: "Metrics.", content: { text/plain: { schema: { type: string } } } }
  /openapi.yaml:
    get:
      operationId: openapi
      summary: This document.
      security: [{}]
      responses:
        "200": { description: "OpenAPI 3.1.", content: { application/yaml: { schema: { type: string } } } }
  /:
    get:
      operationId: index
      summary: The web front-end (the built files of web/, or --web-root DIR); without a build, a short page saying how to make one. Other GET paths outside /v1 are the front-end's files (404 problem when absent).
      security: [{}]
      responses:
        "200": { description: "HTML.", content: { text/html: { schema: { type: string } } } }
