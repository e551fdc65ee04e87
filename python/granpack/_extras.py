"""Optional dependencies, by the extra that installs them: a missing one is an ImportError in
one line that says what to install."""
from __future__ import annotations

import importlib

EXTRAS = {"matplotlib": ("plot", "figures"), "meshio": ("export", "VTK export"),
          "pandas": ("sweep", "sweeps"), "dask.distributed": ("sweep", "sweeps"),
          "pyarrow": ("sweep", "sweep tables as Parquet"), "tqdm": ("progress", "progress bars"),
          "highspy": ("stability", "the stability check and settling"),
          "scipy.sparse": ("stability", "the stability check and settling"),
          "pypardiso": ("pardiso", "the frame's PARDISO solver (solver='pardiso')")}


def need(module: str):
    """Import ``module`` or raise ImportError naming the extra that provides it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        extra, what = EXTRAS[module]
        raise ImportError(f"{module.split('.')[0]} is needed for {what}; install it with: "
                          f"pip install 'granpack[{extra}]'") from None
