"""Compatibility module, kept for one release: the figures are now the
package :mod:`meso_ddt.figures` (style, steady, sweeps, transient, studies,
ignition_map, dispatch). Import from there; this module re-exports the old
names."""
from .figures.dispatch import _attr, figure_for_file, file_kind, plot_file  # noqa: F401
from .figures.steady import (  # noqa: F401
    _T0, _faces, _lam_map, _line, _map, _mass_fraction, _on_r, _on_xi, _r_o, _rc_panel, _title, _xi_axis,
    _xi_window, core_radius, fig2, fig4, fig5, fig6, fig_steady, hot_spot_mass_fraction)
from .figures.style import (  # noqa: F401
    FORMATS, GW_CM3, MM, MPA, PARAM_LABELS, PER_CM3, UM, US, _check_output, _fig, _log_labels, _LogLabels,
    _need, _plain, _pow10, _tag, _unit_label, save)
from .figures.sweeps import (  # noqa: F401
    _COLOURS, _STYLES, EXPERIMENT, SYMBOLS, _baseline_point, _fig7, _param_label, _param_value,
    _threshold_curves, fig7, fig7_closures, sweep_baseline)
from .figures.transient import (  # noqa: F401
    IGNITED_GREY, _history, _hot_spot_scale, _ignition_marks, _refine_time, _transient_title, _x_digits,
    fig_transient)

__all__ = ["fig2", "fig4", "fig5", "fig6", "fig7", "fig7_closures", "fig_steady", "fig_transient",
           "hot_spot_mass_fraction", "core_radius", "sweep_baseline", "figure_for_file", "plot_file",
           "file_kind", "save"]
