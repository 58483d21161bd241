# accmocap at scale: the API, decode workers and PostgreSQL (DESIGN.md section 3).
#   docker compose up --build        -> http://localhost:8000
# The port is published on the loopback interface only; to serve a LAN, set ACCMOCAP_BIND to
# the address to listen on and ACCMOCAP_ALLOWED_HOSTS to the names people type, e.g.
#   ACCMOCAP_BIND=0.0.0.0 ACCMOCAP_ALLOWED_HOSTS='["studio.lan","192.168.1.20"]' docker compose up
# The API and the workers share the blob folder through the `blobs` volume (the local blob
# store); the database is the only other thing they share. Scale workers with
#   docker compose up --scale worker=4
x-accmocap: &accmocap
  build:
    context: .
    dockerfile_inline: |
      FROM node:20-bookworm-slim AS web
      WORKDIR /src
      COPY web/package.json web/package-lock.json web/
      RUN cd web && npm ci --no-audit --no-fund
      COPY shared shared
      COPY web web
      RUN cd web && npm run build

      FROM python:3.11-slim-bookworm
      RUN apt-get update && apt-get install -y --no-install-recommends libsndfile1 \
          && rm -rf /var/lib/apt/lists/*
      WORKDIR /app
      COPY pyproject.toml setup.py ./
      COPY server server
      COPY shared shared
      COPY fixtures/demo fixtures/demo
      # no compiler in this image: the decoder's optional C kernel is skipped (scipy fallback)
      RUN pip install --no-cache-dir -e .
      COPY --from=web /src/web/dist web/dist
      ENV ACCMOCAP_DATA_DIR=/data ACCMOCAP_WEB_DIST=/app/web/dist ACCMOCAP_DEMO_DIR=/app/fixtures/demo
  environment:
    DATABASE_URL: postgresql://accmocap:accmocap@db:5432/accmocap
    ACCMOCAP_DATA_DIR: /data
    ACCMOCAP_MAX_UPLOAD_BYTES: "2147483648"
  volumes:
    - blobs:/data
  restart: unless-stopped

services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: accmocap
      POSTGRES_PASSWORD: accmocap
      POSTGRES_DB: accmocap
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U accmocap -d accmocap"]
      interval: 5s
      timeout: 3s
      retries: 20
    restart: unless-stopped

  app:
    <<: *accmocap
    # decoding happens in the worker service, not in the API processes
    command: ["accmocap", "serve", "--host", "0.0.0.0", "--port", "8000", "--no-worker"]
    environment:
      DATABASE_URL: postgresql://accmocap:accmocap@db:5432/accmocap
      ACCMOCAP_DATA_DIR: /data
      ACCMOCAP_MAX_UPLOAD_BYTES: "2147483648"
      ACCMOCAP_ALLOWED_HOSTS: ${ACCMOCAP_ALLOWED_HOSTS:-["localhost","127.0.0.1"]}
    ports:
      - "${ACCMOCAP_BIND:-127.0.0.1}:8000:8000"
    depends_on:
      db:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=3)"]
      interval: 10s
      timeout: 5s
      retries: 6
      start_period: 20s

  worker:
    <<: *accmocap
    command: ["accmocap", "worker"]
    environment:
      DATABASE_URL: postgresql://accmocap:accmocap@db:5432/accmocap
      ACCMOCAP_DATA_DIR: /data
      ACCMOCAP_WORKER_ALIVE_FILE: /tmp/worker-alive
    depends_on:
      db:
        condition: service_healthy
      app:
        condition: service_healthy  # the app applied the migrations
    healthcheck:
      # the worker loop touches the file every poll (and the heartbeat thread keeps the
      # lease while a decode runs); a stale file means the loop is stuck
      test: ["CMD", "python", "-c",
             "import os, time, sys; sys.exit(time.time() - os.path.getmtime('/tmp/worker-alive') > 120)"]
      interval: 15s
      timeout: 5s
      retries: 3
      start_period: 30s

volumes:
  pgdata:
  blobs:
