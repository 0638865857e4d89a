"""Every query and every commit of the GCS. Routes parse and present; services decide and store.

Each write function records an audit entry in the same transaction and commits
once at its end, so a refused request leaves nothing behind.
"""
