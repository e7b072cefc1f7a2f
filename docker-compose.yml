# plumeforge on one or more hosts with Docker: a coordinator (embedded Zenoh
# router, SQLite store on a volume, no local workers) and workers that connect
# to it. Scale out with:
#
#   docker compose up -d --scale worker=8
#
# Workers on other machines join the same coordinator with
#   plumeforge worker --connect tcp/THIS-HOST:7447 --processes N
# (docs/deploy.md; secure the router before exposing 7447 beyond a trusted LAN).
name: plumeforge

x-image: &image
  image: plumeforge:latest
  build:
    context: .
    dockerfile: deploy/Dockerfile
  init: true  # tini as PID 1: signals forwarded, worker processes reaped
  restart: unless-stopped

services:
  coordinator:
    <<: *image
    command: ["up", "--workers", "0", "--zenoh", "tcp/0.0.0.0:7447",
              "--db", "/data/plumeforge.db", "--log-level", "INFO",
              "--host", "0.0.0.0", "--port", "8000"]
    environment:
      # When set, POST/PUT/PATCH/DELETE on the API need "Authorization: Bearer <token>"
      # (docs/api.md). Set it before publishing 8000 beyond this host.
      PLUMEFORGE_API_TOKEN: ${PLUMEFORGE_API_TOKEN:-}
    ports:
      # Zenoh: workers connect here. To expose it on one interface only,
      # write "192.0.2.10:7447:7447".
      - "7447:7447"
      # REST API (docs/api.md): the container listens on all its interfaces,
      # the host publishes it on loopback only. Write "8000:8000" to expose
      # it, with PLUMEFORGE_API_TOKEN set.
      - "127.0.0.1:8000:8000"
    volumes:
      - plumeforge-data:/data  # plumeforge.db and its -wal/-shm files
    # SIGTERM: the coordinator closes; an uncommitted generation is redone on restart.
    stop_grace_period: 30s

  worker:
    <<: *image
    # One worker process per container: `--scale worker=N` gives N processes.
    command: ["worker", "--connect", "tcp/coordinator:7447", "--processes", "1"]
    depends_on:
      - coordinator
    # SIGTERM: finish the job being evaluated, give prefetched ones back, exit.
    stop_grace_period: 60s

volumes:
  plumeforge-data:
