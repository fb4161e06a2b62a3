"""Compatibility module, kept for one release: the ignition map is now
:mod:`meso_ddt.figures.ignition_map`. Import from there; this module
re-exports the old names."""
from .figures.ignition_map import (  # noqa: F401
    AXES, NO_IGNITION, RAMP, RAMP_TOL, _full_speed, _is_log, _legend_handles, _levels, _panel, ignition_map,
    is_map, map_fields)
