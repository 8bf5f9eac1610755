# docker compose -f docker/compose.yaml up --build
services:
  subflow:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: subflow:latest
    ports:
      - "8080:8080"
    environment:
      SUBFLOW_WORKERS: "2"
      SUBFLOW_QUEUE_CAPACITY: "16"
      SUBFLOW_CACHE_BYTES: "512M"
      SUBFLOW_JOB_TIME_LIMIT: "10m"
      SUBFLOW_RESULT_TTL: "1h"
      # SUBFLOW_API_KEY: "change-me"
      # SUBFLOW_CORS_ORIGINS: "https://app.example"
    # The image's HEALTHCHECK, spelled out so `docker compose ps` reads the same here.
    healthcheck:
      test: ["CMD-SHELL", "curl -fsS http://127.0.0.1:8080/healthz || exit 1"]
      interval: 15s
      timeout: 3s
      start_period: 5s
      retries: 3
    stop_grace_period: 30s
    restart: unless-stopped
