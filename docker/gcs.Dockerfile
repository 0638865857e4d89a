# The Skydrop GCS: the FastAPI server with the built browser UI.
# Built by docker-compose.yml from the repository root.

FROM node:20-bookworm-slim AS web
WORKDIR /src/gcs_web
COPY gcs_web/package.json gcs_web/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY gcs_web/ ./
RUN npm run build

FROM python:3.11-slim-bookworm
ENV PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /app
COPY pyproject.toml README.md alembic.ini ./
COPY skydrop_contracts/ skydrop_contracts/
COPY gcs_server/ gcs_server/
COPY drone_agent/ drone_agent/
COPY migrations/ migrations/
COPY --from=web /src/gcs_web/dist/ gcs_web/dist/
# Editable, so the GCS finds migrations/ and gcs_web/dist next to its sources.
RUN pip install -e . && useradd --system --home /app skydrop && mkdir -p /app/data && chown skydrop /app/data
USER skydrop
ENV SKYDROP_HOST=0.0.0.0 SKYDROP_PORT=8000 SKYDROP_DATA_DIR=/app/data
EXPOSE 8000
CMD ["sh", "-c", "skydrop-gcs db upgrade && exec skydrop-gcs serve"]
