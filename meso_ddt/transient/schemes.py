"""The registry of bulk schemes: ``[run] scheme`` names one of
:data:`SCHEMES`, looked up once per run by :func:`scheme_class`.

A scheme is a subclass of :class:`~meso_ddt.transient.bulk.BulkState` in a
module of its own, with ``name``, ``for_run(q, x_f, s, model, piston_table, cfg)``,
``advance``, ``step`` (its :class:`~meso_ddt.transient.bulk.StageRecord`
for the spheres), ``check``, and optionally ``stats`` and ``describe``
(its summary entries and its part of the one-line summary). A third scheme
is that module plus one line here. The classes are imported on first use,
so the config (which lists the names) does not load the kernels.
"""
from __future__ import annotations

from importlib import import_module

# name -> "module:class"
SCHEMES = {
    "explicit": "meso_ddt.transient.stepper:ExplicitBulk",
    "implicit": "meso_ddt.transient.implicit:ImplicitBulk",
}


def scheme_class(name: str):
    """The bulk class of scheme ``name`` (a key of :data:`SCHEMES`)."""
    module, cls = SCHEMES[name].split(":")
    return getattr(import_module(module), cls)
