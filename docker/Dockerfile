# Subflow service image: `subflow serve` on 0.0.0.0:8080 as a non-root user.
#   docker build -f docker/Dockerfile -t subflow .
#   docker run --rm -p 8080:8080 subflow
# Build stage: the -dev packages, a Release build of the one binary (tests and benchmarks off).
FROM debian:bookworm AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential cmake ninja-build pkg-config ca-certificates \
      libeigen3-dev nlohmann-json3-dev libboost-dev libboost-system-dev libspdlog-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY engine/ engine/
COPY api/ api/
COPY server/ server/
COPY proto-schemas/ proto-schemas/
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSUBFLOW_BUILD_TESTS=OFF -DSUBFLOW_BUILD_BENCH=OFF \
 && cmake --build build --target subflow \
 && strip build/subflow

# Runtime stage: only the shared libraries the binary links (spdlog + fmt; Boost.Asio/Beast
# are header-only here) and curl for the health check.
FROM debian:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libspdlog1.10 libfmt9 curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin subflow
COPY --from=build /src/build/subflow /usr/local/bin/subflow
COPY examples/ /usr/share/subflow/examples/
USER subflow
ENV SUBFLOW_HOST=0.0.0.0 \
    SUBFLOW_PORT=8080 \
    SUBFLOW_LOG_FORMAT=json
EXPOSE 8080
HEALTHCHECK --interval=15s --timeout=3s --start-period=5s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/subflow", "serve"]
