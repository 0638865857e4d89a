"""Data contracts shared by the GCS, the agent and the UI.

Nothing here imports ``gcs_server`` or ``drone_agent``: both sides import this
package, never each other.
"""
