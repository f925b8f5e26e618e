"""report: figures and the HTML page of a mission run (plotting lives only here; matplotlib Agg)."""

from .html import mission_html
from .mission import mission_figures

__all__ = ["mission_figures", "mission_html"]
