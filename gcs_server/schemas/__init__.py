"""Request and response shapes of the HTTP API (pydantic v2), kept apart from the tables."""
