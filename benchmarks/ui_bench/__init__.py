"""UI benchmark: many vehicles live in Chromium (``python -m benchmarks.ui_bench``)."""
