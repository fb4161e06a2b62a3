"""TOML text of parameters, for the ``config`` attribute of output files."""
from __future__ import annotations

import tomli_w

from .params import Params


def params_toml(params: Params, **sections) -> str:
    """The resolved parameters (and any extra sections) as TOML text."""
    doc = {"params": {k: v for k, v in params.as_dict().items() if v is not None}}
    doc.update({k: v for k, v in sections.items() if v})
    return tomli_w.dumps(doc)
