# Two dcr nodes sharing one PostgreSQL 15 job database: either node accepts jobs, any
# node's workers run them, and each node answers for every job.
#
#   docker compose -f docker/compose.yaml up --build
#   curl -s localhost:8081/readyz; curl -s localhost:8082/readyz
#
# node-a listens on host port 8081, node-b on 8082; the portal is at http://localhost:8081/.
name: dcr

x-dcr-node: &dcr-node
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: dcr:local
  restart: unless-stopped
  depends_on:
    postgres:
      condition: service_healthy
  # Running jobs get DCR_SHUTDOWN_GRACE_S (20 s) to finish on `docker compose stop`.
  stop_grace_period: 30s

services:
  postgres:
    image: postgres:15-bookworm
    environment:
      POSTGRES_USER: dcr
      POSTGRES_PASSWORD: dcr
      POSTGRES_DB: dcr
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U dcr -d dcr"]
      interval: 5s
      timeout: 3s
      retries: 20
      start_period: 10s
    restart: unless-stopped

  node-a:
    <<: *dcr-node
    environment:
      DCR_DATABASE_URL: postgres://dcr:dcr@postgres:5432/dcr
      DCR_NODE: node-a
      DCR_WORKERS: "2"
    ports:
      - "8081:8080"

  node-b:
    <<: *dcr-node
    environment:
      DCR_DATABASE_URL: postgres://dcr:dcr@postgres:5432/dcr
      DCR_NODE: node-b
      DCR_WORKERS: "2"
    ports:
      - "8082:8080"

volumes:
  pgdata:
