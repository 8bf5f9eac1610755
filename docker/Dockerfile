# Subflow service image: `subflow serve` on 0.0.0.0:8080 as a non-root user, with the web
# front-end at /. Build from the repository root (the context must be the whole tree):
#   docker build -f docker/Dockerfile -t subflow .
#   docker run --rm -p 8080:8080 subflow
# scripts/lint-docker checks this file offline (stages, packages, COPY sources, the runtime's
# libraries against what the binary links).

# Web stage: the front-end's Vite build (web/dist). Vite 7 needs Node >= 20.19, newer than
# bookworm's nodejs 18, hence the Node project's bookworm image.
FROM node:22-bookworm-slim AS web
WORKDIR /src/web
COPY web/package.json web/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY web/ ./
# The front-end bundles the shipped examples (../examples/*.json) at build time.
COPY examples/ ../examples/
RUN npm run build

# Build stage: the -dev packages of scripts/setup that the binary needs (the test-only ones,
# GoogleTest, Google Benchmark and OpenSubdiv, are left out) and a Release build of the one
# binary, tests and benchmarks off.
FROM debian:bookworm AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      build-essential cmake ninja-build pkg-config ca-certificates \
      libeigen3-dev nlohmann-json3-dev libboost-dev libboost-system-dev libspdlog-dev \
      libsuitesparse-dev libopenblas-dev \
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

# Runtime stage: only the shared libraries the binary links (spdlog + fmt, UMFPACK on OpenBLAS;
# Boost.Asio/Beast are header-only here) and curl for the health check.
FROM debian:bookworm-slim AS runtime
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libspdlog1.10 libfmt9 libumfpack5 libopenblas0 curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin subflow
COPY --from=build /src/build/subflow /usr/local/bin/subflow
COPY --from=web /src/web/dist/ /usr/share/subflow/web/
COPY examples/ /usr/share/subflow/examples/
USER subflow
ENV SUBFLOW_HOST=0.0.0.0 \
    SUBFLOW_PORT=8080 \
    SUBFLOW_LOG_FORMAT=json \
    SUBFLOW_WEB_ROOT=/usr/share/subflow/web
EXPOSE 8080
# Shell form so that a port changed with -e SUBFLOW_PORT=... is the one probed.
HEALTHCHECK --interval=15s --timeout=3s --start-period=5s --retries=3 \
  CMD curl -fsS "http://127.0.0.1:${SUBFLOW_PORT}/healthz" || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/subflow", "serve"]
