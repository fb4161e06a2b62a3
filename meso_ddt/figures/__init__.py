"""The figures of meso_ddt output (matplotlib, Agg canvas, PNG/PDF/SVG).

Modules, bottom to top (each imports only the ones above it in this list):

* :mod:`.style` - units, labels (``PARAM_LABELS``), the Agg Figure, tick
  labels, :func:`save`
* :mod:`.steady` - :func:`fig2` (bulk wave, paper Fig. 2), :func:`fig4`
  (localized heating, Fig. 4), :func:`fig5` (heating and reaction, Fig. 5),
  :func:`fig6` (bulk T and lam, Fig. 6), :func:`fig_steady` (overview of
  any steady file)
* :mod:`.sweeps` - :func:`fig7` (thresholds of a sweep file, Fig. 7) and
  :func:`fig7_closures` (several sweep files overlaid), :func:`fig_bimodal`
  (a two-class bed against its fine fraction)
* :mod:`.transient` - :func:`fig_transient` (x-t diagrams and hot-spot
  history of a transient file)
* :mod:`.studies` - :func:`pop_plot` (run to ignition of a transient
  sweep) and :func:`fig_tube_threshold` (the runs of a tube-threshold search)
* :mod:`.ignition_map` - :func:`ignition_map` (a transient sweep over two
  settings)
* :mod:`.dispatch` - :func:`figure_for_file`, the Figure ``meso-ddt plot``
  draws for a steady, transient, sweep or tube-threshold file;
  :func:`plot_file` saves it; :func:`file_kind`

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas,
so importing this package never changes the pyplot backend.
"""
from .dispatch import figure_for_file, file_kind, plot_file
from .ignition_map import ignition_map, is_map, map_fields
from .steady import core_radius, fig2, fig4, fig5, fig6, fig_steady, hot_spot_mass_fraction
from .studies import fig_tube_threshold, pop_plot
from .style import PARAM_LABELS, save
from .sweeps import fig7, fig7_closures, fig_bimodal, sweep_baseline
from .transient import fig_transient

__all__ = ["fig2", "fig4", "fig5", "fig6", "fig7", "fig7_closures", "fig_steady", "fig_transient",
           "fig_bimodal", "pop_plot", "fig_tube_threshold", "ignition_map", "is_map", "map_fields",
           "hot_spot_mass_fraction", "core_radius", "sweep_baseline", "PARAM_LABELS",
           "figure_for_file", "plot_file", "file_kind", "save"]
