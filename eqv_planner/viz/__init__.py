"""Meshcat views (live on localhost, or standalone HTML): runs, dataset observations, families."""

from .meshcat_io import open_meshcat, write_html
from .run_view import RunViz

__all__ = ["RunViz", "open_meshcat", "write_html"]
