"""highalpha: non-linear high-angle-of-attack aerodynamic models against flight test.

The everyday entry points::

    import highalpha as ha
    model = ha.load_model("f16")                 # a bundled database name or a folder
    result = model.evaluate(alpha=35.0, beta=-5.0, V=300.0)
    record = ha.read_record("flight.parquet")    # data file + channel map
    report = ha.overdrive([record], model)       # model vs flight at every slice

Heavy parts load on first use, so ``import highalpha`` stays quick.
"""

from importlib import import_module
from typing import Any

from highalpha import compilation

compilation.install()  # one line on stderr while a kernel compiles (first run after an install)

__version__ = "0.1.0"

# Nothing that defines a kernel is imported here: the command line may still choose to run
# the kernels as Python (highalpha.launch), which numba decides at their definition.
_LAZY = {
    "Breakpoints": "highalpha.tables",
    "OutOfRange": "highalpha.tables",
    "Table": "highalpha.tables",
    "TableError": "highalpha.tables",
    "load_model": "highalpha.aero",
    "AeroModel": "highalpha.aero",
    "Database": "highalpha.database",
    "load_database": "highalpha.database",
    "FlightRecord": "highalpha.flight",
    "read_record": "highalpha.flight",
    "extract_coefficients": "highalpha.identification",
    "overdrive": "highalpha.correlation",
    "overdrive_streaming": "highalpha.correlation",
    "Edit": "highalpha.database",
    "apply_edits": "highalpha.database",
    "fit_corrections": "highalpha.update",
    "simulate": "highalpha.sim",
    "trim": "highalpha.sim",
    "f16": "highalpha.sim",
}

__all__ = list(_LAZY)


def __getattr__(name: str) -> Any:  # any of the lazily imported names
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'highalpha' has no attribute {name!r}")
