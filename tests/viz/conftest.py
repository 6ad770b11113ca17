"""The viz tests' fixtures: serve_dir (a localhost HTTP server for exported pages) lives with the
page helpers in meshcat_html.py."""

from meshcat_html import serve_dir  # noqa: F401  (a fixture: pytest finds it here)
