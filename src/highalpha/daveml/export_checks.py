"""Check data of an exported model: the project's model evaluated at random envelope points."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from highalpha.aero.buildup import COEFFICIENTS
from highalpha.aero.model import AeroModel
from highalpha.aero.rates import kalviste
from highalpha.daveml.checkdata import Signal, StaticShot
from highalpha.daveml.model import VariableDef

__all__ = ["check_cases", "envelope_points"]


def envelope_points(
    model: AeroModel,
    count: int,
    *,
    seed: int = 0,
    rate_limit: float = 2.0,
    zero_fraction: float = 0.05,
) -> dict[str, np.ndarray]:
    """Random points across the model's declared envelope, by input name.

    Each input is uniform over its declared range; an unbounded side (the body rates) is taken
    as ``rate_limit`` from zero. A fraction ``zero_fraction`` of the values of each input whose
    range contains zero are exactly zero, so the sgn(0) = +1 branches are met.
    """
    rng = np.random.default_rng(seed)
    points = {}
    for name, item in model.inputs.items():
        low = item.low if math.isfinite(item.low) else -rate_limit
        high = item.high if math.isfinite(item.high) else rate_limit
        values = rng.uniform(low, high, count)
        if low <= 0.0 <= high and zero_fraction > 0:
            values[rng.random(count) < zero_fraction] = 0.0
        points[name] = values
    return points


def check_cases(
    model: AeroModel,
    record: Mapping[str, Mapping[str, str]],
    variables: Mapping[str, VariableDef],
    count: int,
    seed: int,
    tolerance: float,
    rate_limit: float,
) -> list[StaticShot]:
    if count <= 0:
        return []
    points = envelope_points(model, count, seed=seed, rate_limit=rate_limit)
    # The first case has every input that has a default at it (for the F-16: controls and rates
    # zero), which meets the sgn(0) and Omega = 0 branches.
    for name, item in model.inputs.items():
        if item.default is not None:
            points[name][0] = item.default
    result = model.evaluate(**points)
    rates = kalviste(
        points["alpha"], points["beta"], points["p"], points["q"], points["r"], model.rate_method
    )
    shots = []
    for k in range(count):
        inputs = tuple(
            Signal(
                float(points[name][k]),
                name=var_id,
                units=variables[var_id].units,
            )
            for name, var_id in record["inputs"].items()
        )
        outputs = []
        for coefficient in COEFFICIENTS:
            value = float(np.ravel(result.total[coefficient])[k])
            var_id = record["totals"][coefficient]
            outputs.append(_output(var_id, value, tolerance))
        for key, var_id in record["components"].items():
            coefficient, name = key.split(".", 1)
            value = float(np.ravel(result.components[coefficient][name])[k])
            outputs.append(_output(var_id, value, tolerance))
        internals = tuple(
            Signal(float(np.ravel(rates[name])[k]), var_id=record["rates"][name])
            for name in ("Omega", "p_osc", "q_osc", "r_osc")
        )
        shots.append(
            StaticShot(
                name=f"envelope_{k + 1:02d}",
                inputs=inputs,
                outputs=tuple(outputs),
                internals=internals,
                description=(
                    "highalpha model evaluation at a random point of the declared envelope "
                    f"(seed {seed}); tolerance {tolerance:g} x max(1, |value|)"
                    + ("; inputs with a default at it" if k == 0 else "")
                ),
            )
        )
    return shots


def _output(var_id: str, value: float, tolerance: float) -> Signal:
    return Signal(value, name=var_id, units="nd", tol=tolerance * max(1.0, abs(value)))
