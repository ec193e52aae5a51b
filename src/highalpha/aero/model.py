"""The aerodynamic model: a database's build-up evaluated with every component kept by name."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TypeAlias, TypedDict

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from highalpha.aero.axes import body_to_stability, body_to_wind
from highalpha.aero.buildup import COEFFICIENTS, CompiledBuildUp, compile_buildup
from highalpha.aero.kernel import (
    FLAG_LOW_AIRSPEED,
    FLAG_NAN_INPUT,
    FLAG_TABLE_CLAMPED,
    evaluate_slices,
)
from highalpha.aero.rates import kalviste
from highalpha.database import Database, DatabaseError, load_database
from highalpha.expressions import evaluate_numpy
from highalpha.jsonvalue import JsonValue
from highalpha.tables import Table

CHUNK = 1 << 16

#: A coefficient or input value: a float for scalar inputs, else an array of the input shape.
CoefficientValue: TypeAlias = float | NDArray[np.float64]


class ModelInputError(ValueError):
    """Inputs to the model are wrong: unknown or missing names, shapes that do not broadcast."""


class ComponentTerms(TypedDict):
    """One component as ``table(*args) * factor`` (:meth:`AeroModel.component_terms`)."""

    table: str
    args: list[NDArray[np.float64]]
    factor: NDArray[np.float64]


@dataclass
class AeroResult:
    """Totals and every component's contribution of the six body-axis coefficients.

    Attributes
    ----------
    total
        Coefficient name -> value (float for scalar inputs, else an array of the input shape).
    components
        Coefficient name -> {component name -> value}; only the components that were kept.
    flags
        Per-slice bit flags (see :meth:`AeroModel.describe_flags`).
    inputs
        The inputs as evaluated (defaults filled in).
    """

    total: dict[str, CoefficientValue]
    components: dict[str, dict[str, CoefficientValue]]
    flags: NDArray[np.int64] | int
    inputs: dict[str, CoefficientValue]
    model: AeroModel

    @property
    def outside_envelope(self) -> np.bool_ | NDArray[np.bool_]:
        """True where an input was outside its declared range or a table clamped an argument."""
        return (np.asarray(self.flags) & ~FLAG_NAN_INPUT) != 0

    @property
    def invalid(self) -> np.bool_ | NDArray[np.bool_]:
        """True where an input was NaN (the coefficients of that slice are NaN)."""
        return (np.asarray(self.flags) & FLAG_NAN_INPUT) != 0

    def stability_axes(self) -> dict[str, NDArray[np.float64]]:
        """CL, CD, CY and stability-axis moments."""
        return body_to_stability(self.total, self.inputs["alpha"])

    def wind_axes(self) -> dict[str, NDArray[np.float64]]:
        """CL, CD, CY_wind and wind-axis moments."""
        ratio = self.model.reference["cbar"] / self.model.reference["b"]
        return body_to_wind(self.total, self.inputs["alpha"], self.inputs["beta"], ratio)

    def to_frame(self) -> pd.DataFrame:
        """One row per slice: inputs, totals and ``coefficient.component`` columns, flags."""
        columns: dict[str, NDArray[np.generic]] = {k: np.ravel(v) for k, v in self.inputs.items()}
        columns |= {k: np.ravel(v) for k, v in self.total.items()}
        for coefficient, parts in self.components.items():
            columns |= {f"{coefficient}.{name}": np.ravel(v) for name, v in parts.items()}
        columns["flags"] = np.ravel(self.flags)
        return pd.DataFrame(columns)

    def to_dict(self) -> dict[str, JsonValue]:
        """Plain-Python form: ``{"total": {...}, "components": {...}, "flags": ...}``."""

        def listed(x: CoefficientValue | NDArray[np.int64] | int) -> JsonValue:
            return x.tolist() if isinstance(x, np.ndarray) else x

        return {
            "total": {k: listed(v) for k, v in self.total.items()},
            "components": {
                c: {n: listed(v) for n, v in parts.items()} for c, parts in self.components.items()
            },
            "flags": listed(self.flags),
            "flag_descriptions": self.model.describe_flags(
                int(np.bitwise_or.reduce(np.ravel(self.flags)))
            )
            if np.size(self.flags)
            else [],
        }


class AeroModel:
    """A compiled aerodynamic model of one database.

    Parameters
    ----------
    database
        An aerodynamic database (one with a build-up).
    """

    def __init__(self, database: Database) -> None:
        if database.buildup is None:
            raise DatabaseError(f"database {database.name!r} has no build-up (not an aero model)")
        self.database = database
        try:
            self.compiled: CompiledBuildUp = compile_buildup(database.buildup, database.tables)
        except ValueError as error:
            raise DatabaseError(f"database {database.name!r}: {error}") from None
        self.inputs = {i.name: i for i in self.compiled.inputs}
        self.reference = dict(self.compiled.reference)
        self.component_keys = tuple(c.key for c in self.compiled.components)
        #: Objects derived from this model and kept with it, by name (the attribution's
        #: sensitivity model): built once per process and never pickled, so that a worker
        #: receives the model alone and derives its own.
        self.derived: dict[str, object] = {}

    def __getstate__(self) -> dict[str, object]:
        state = self.__dict__.copy()
        state["derived"] = {}
        return state

    # -- description -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """Database name and version."""
        return f"{self.database.name} v{self.database.version}"

    @property
    def rate_method(self) -> str:
        """The Kalviste decomposition method of this database."""
        return self.compiled.rate_method

    def components_of(self, coefficient: str) -> tuple[str, ...]:
        """Names of the components of one coefficient, in evaluation order."""
        return tuple(c.name for c in self.compiled.components if c.coefficient == coefficient)

    def describe_flags(self, flags: int) -> list[str]:
        """Readable meaning of a flag value."""
        meaning = []
        for k, item in enumerate(self.compiled.inputs):
            if flags & (1 << k):
                meaning.append(f"{item.name} outside {item.low:g}..{item.high:g} {item.unit}")
        if flags & int(FLAG_TABLE_CLAMPED):
            meaning.append("a table argument was outside its breakpoints (value held)")
        if flags & int(FLAG_LOW_AIRSPEED):
            meaning.append("airspeed below the minimum for rate non-dimensionalisation")
        if flags & int(FLAG_NAN_INPUT):
            meaning.append("an input was NaN")
        return meaning

    # -- variants ----------------------------------------------------------------------------
    def with_rate_method(self, method: str) -> AeroModel:
        """The same model with another rate decomposition (``body``, ``projection``, ...)."""
        buildup = dict(self.database.buildup or {})
        buildup["rates"] = {**buildup.get("rates", {}), "method": method}
        return AeroModel(
            self.database.derive(f"rate method {method}", buildup=buildup, version="variant")
        )

    def configure(
        self, replacements: Mapping[str, Table] | Database, description: str = ""
    ) -> AeroModel:
        """A configuration: this model with some tables replaced on the same breakpoints."""
        tables = replacements.tables if isinstance(replacements, Database) else replacements
        unknown = sorted(set(tables) - set(self.database.tables))
        if unknown:
            raise DatabaseError(
                f"configuration replaces tables the base database does not have: {unknown}"
            )
        label = description or (
            replacements.name if isinstance(replacements, Database) else "configuration"
        )
        return AeroModel(self.database.derive(label, tables=dict(tables)))

    # -- evaluation --------------------------------------------------------------------------
    def _input_arrays(
        self, values: Mapping[str, ArrayLike | None]
    ) -> tuple[np.ndarray, tuple, dict]:
        unknown = sorted(set(values) - set(self.inputs))
        if unknown:
            raise ModelInputError(
                f"unknown model input {unknown}; the inputs are {list(self.inputs)}"
            )
        arrays = {}
        for name, item in self.inputs.items():
            if name in values and values[name] is not None:
                value = values[name]
                if hasattr(value, "units") and hasattr(value, "to"):  # a pint Quantity
                    value = value.to(_pint_unit(item.unit)).magnitude
                arrays[name] = np.asarray(value, dtype=np.float64)
            elif item.default is not None:
                arrays[name] = np.float64(item.default)
            else:
                raise ModelInputError(f"model input {name!r} ({item.unit}) is required")
        try:
            broadcast = np.broadcast_arrays(*arrays.values())
        except ValueError:
            shapes = {k: np.shape(v) for k, v in arrays.items()}
            raise ModelInputError(f"model inputs do not broadcast together: {shapes}") from None
        shape = broadcast[0].shape
        stacked = np.empty((len(arrays), broadcast[0].size))
        for row, array in enumerate(broadcast):
            stacked[row] = array.ravel()
        return stacked, shape, dict(zip(arrays, broadcast, strict=True))

    def evaluate(self, keep: str | Iterable[str] = "all", **inputs: ArrayLike) -> AeroResult:
        """Evaluate the model; inputs by name in their declared units (see :attr:`inputs`).

        Parameters
        ----------
        keep
            ``"all"`` components, ``"totals"`` only, or an iterable of ``"Cl.basic"``-style keys;
            memory grows with what is kept (evaluation runs in chunks).
        **inputs
            Scalars or arrays that broadcast together. Omitted inputs take their defaults.
        """
        stacked, shape, broadcast = self._input_arrays(inputs)
        keys = self._kept(keep)
        index = [self.component_keys.index(k) for k in keys]
        n = stacked.shape[1]
        n_components = len(self.component_keys)
        program, build = self.compiled.program, self.compiled.build
        flags = np.empty(n, np.int64)
        if len(index) == n_components:
            # Everything kept: the kernel writes straight into the result.
            kept = np.empty((n_components, n))
            totals = np.empty((6, n))
            evaluate_slices(program, build, stacked, kept, totals, flags)
        else:
            # Part kept: chunks through one buffer, so memory grows with what is kept only.
            totals = np.empty((6, n))
            kept = np.empty((len(index), n))
            buffer = np.empty((n_components, min(n, CHUNK)))
            buffer_totals = np.empty((6, min(n, CHUNK)))
            for start in range(0, n, CHUNK):
                stop = min(n, start + CHUNK)
                if stop - start != buffer.shape[1]:  # the last, shorter chunk: contiguous too
                    buffer = np.empty((n_components, stop - start))
                    buffer_totals = np.empty((6, stop - start))
                evaluate_slices(
                    program,
                    build,
                    np.ascontiguousarray(stacked[:, start:stop]),
                    buffer,
                    buffer_totals,
                    flags[start:stop],
                )
                totals[:, start:stop] = buffer_totals
                if index:
                    kept[:, start:stop] = buffer[index]

        def shaped(row: NDArray[np.float64]) -> CoefficientValue:
            return float(row[0]) if shape == () else row.reshape(shape)

        total = {c: shaped(totals[k]) for k, c in enumerate(COEFFICIENTS)}
        components: dict[str, dict[str, CoefficientValue]] = {c: {} for c in COEFFICIENTS}
        for row, key in enumerate(keys):
            coefficient, name = key.split(".", 1)
            components[coefficient][name] = shaped(kept[row])
        flag_values = int(flags[0]) if shape == () else flags.reshape(shape)
        plain_inputs = {k: (float(v) if shape == () else v) for k, v in broadcast.items()}
        return AeroResult(total, components, flag_values, plain_inputs, self)

    def stack_inputs(self, **inputs: ArrayLike) -> np.ndarray:
        """Inputs as the (n_inputs, n) array :meth:`evaluate_into` takes (defaults filled)."""
        return self._input_arrays(inputs)[0]

    def evaluate_into(
        self,
        stacked: np.ndarray,
        components: np.ndarray,
        totals: np.ndarray,
        flags: np.ndarray,
    ) -> None:
        """Evaluate into caller-owned arrays (no allocation), for loops over many chunks.

        ``stacked`` is (n_inputs, n) from :meth:`stack_inputs`; ``components`` is
        (n_components, n) in :attr:`component_keys` order, ``totals`` (6, n), ``flags`` (n,)
        int64; all C-contiguous.
        """
        n = stacked.shape[1]
        shapes = {
            "components": (components.shape, (len(self.component_keys), n)),
            "totals": (totals.shape, (6, n)),
            "flags": (flags.shape, (n,)),
        }
        for name, (got, wanted) in shapes.items():
            if got != wanted:
                raise ModelInputError(f"{name} has shape {got}, needs {wanted}")
        arrays = (stacked, components, totals, flags)
        if not all(a.flags.c_contiguous for a in arrays):
            raise ModelInputError("evaluate_into needs C-contiguous arrays")
        evaluate_slices(self.compiled.program, self.compiled.build, *arrays)

    def variables(self, **inputs: ArrayLike) -> dict[str, np.ndarray]:
        """Every named variable of the build-up at the inputs (analysis, not the hot path).

        Inputs (defaults filled), reference constants, the rate variables, derived variables
        and the six totals, as numpy arrays of the broadcast input shape.
        """
        _, shape, broadcast = self._input_arrays(inputs)
        names: dict[str, np.ndarray] = {k: np.asarray(v, float) for k, v in broadcast.items()}
        names |= {k: np.full(shape, v) for k, v in self.reference.items()}
        build = self.compiled.build
        airspeed = np.maximum(names["V"], build.minimum_airspeed)
        parts = kalviste(
            names["alpha"], names["beta"], names["p"], names["q"], names["r"], self.rate_method
        )
        lateral, longitudinal = build.span / (2 * airspeed), build.chord / (2 * airspeed)
        names |= {
            "p_hat": names["p"] * lateral,
            "q_hat": names["q"] * longitudinal,
            "r_hat": names["r"] * lateral,
            "Omega": parts["Omega"],
            "Omega_hat": parts["Omega"] * lateral,
            "p_osc_hat": parts["p_osc"] * lateral,
            "q_osc_hat": parts["q_osc"] * longitudinal,
            "r_osc_hat": parts["r_osc"] * lateral,
        }
        tables = self.database.tables
        for entry in (self.database.buildup or {}).get("variables", []) or []:
            names[entry["name"]] = evaluate_numpy(entry["expression"], names, tables)
        totals = self.evaluate(keep="totals", **inputs).total
        names |= {k: np.asarray(v, float) for k, v in totals.items()}
        return names

    def component_terms(self, key: str, variables: Mapping[str, np.ndarray]) -> ComponentTerms:
        """Table, argument values and factor of one component (``"Cl.basic"``).

        ``variables`` comes from :meth:`variables`. The component's value is
        ``table(*args) * factor``: it is linear in the table's values, which is what a fit of
        table corrections uses.
        """
        spec = next((c for c in self.compiled.components if c.key == key), None)
        if spec is None:
            raise ModelInputError(f"unknown component {key!r}")
        tables = self.database.tables
        shape = np.shape(variables["alpha"])
        factor = (
            np.broadcast_to(evaluate_numpy(spec.factor, variables, tables), shape)
            if spec.factor is not None
            else np.ones(shape)
        )
        args = [np.broadcast_to(evaluate_numpy(a, variables, tables), shape) for a in spec.args]
        return {"table": spec.table, "args": args, "factor": np.asarray(factor, float)}

    def _kept(self, keep: str | Iterable[str]) -> list[str]:
        if keep == "all":
            return list(self.component_keys)
        if keep == "totals":
            return []
        keys = [keep] if isinstance(keep, str) else list(keep)
        unknown = [k for k in keys if k not in self.component_keys]
        if unknown:
            raise ModelInputError(f"unknown component {unknown}; e.g. {self.component_keys[:3]}")
        return keys


def _pint_unit(unit: str) -> str:
    return {"cbar": "dimensionless", "1": "dimensionless", "": "dimensionless"}.get(unit, unit)


def load_model(name_or_path: str | os.PathLike[str] = "f16") -> AeroModel:
    """Load an aerodynamic model: a bundled database name (``"f16"``) or a database folder."""
    return AeroModel(load_database(name_or_path))
