"""Plots and HTML reports."""

from .html import HtmlReport, figure_png

__all__ = ["HtmlReport", "figure_png"]
