"""Plots and HTML reports."""

from .closed_loop import REPORT_SECTIONS, design_report, response_figure, weights_figure
from .html import HtmlReport, figure_png

__all__ = ["HtmlReport", "REPORT_SECTIONS", "design_report", "figure_png", "response_figure", "weights_figure"]
