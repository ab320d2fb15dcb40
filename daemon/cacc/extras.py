"""Optional parts, loaded when used (like cantools' ``_load_subparser``): which package each
needs, which extra of this distribution brings it, and the one line a user sees without it."""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import MissingExtra

DISTRIBUTION = "predictor-cacc"
# importable module -> (the package on PyPI, the extra that installs it)
EXTRAS = {"matplotlib": ("matplotlib", "plots"), "can_remote": ("python-can-remote", "bench"),
          "textual": ("textual", "monitor"), "scipy": ("scipy", "analysis")}


def missing_extra(what: str, err: ModuleNotFoundError) -> MissingExtra:
    """The error for ``what`` (a command or a feature) failing on an absent module."""
    top = (err.name or "").split(".")[0]
    package, extra = EXTRAS.get(top, (top, None))
    how = (f"pip install '{DISTRIBUTION}[{extra}]'" if extra is not None
           else f"pip install {package}")
    return MissingExtra(f"{what} needs {package}, which is not installed: {how}")


def load_plots(what: str) -> ModuleType:
    """``cacc.plots``, or MissingExtra naming matplotlib and the ``plots`` extra."""
    try:
        return importlib.import_module("cacc.plots")
    except ModuleNotFoundError as err:
        raise missing_extra(what, err) from None
