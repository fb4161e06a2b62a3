"""Compatibility module, kept for one release: the study figures are now
:mod:`meso_ddt.figures.studies`. Import from there; this module re-exports
the old names."""
from .figures.studies import AXES, ZONE_STYLE, _axis, _steady_threshold, fig_tube_threshold, pop_plot  # noqa: F401
