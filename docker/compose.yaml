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
    stop_grace_period: 30s
    restart: unless-stopped
