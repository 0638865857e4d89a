"""The HTTP API under /api: thin routers over gcs_server.services."""
