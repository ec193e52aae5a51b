"""F-16 engine: TP-1538 Table VI thrust tables and the Stevens & Lewis power-lag model.

Thrust data ----------- The ``f100_engine`` database (built by
:mod:`highalpha.builders.f100_engine`) holds idle, military and maximum (afterburner) net thrust in
lbf on shared Mach and altitude breakpoint sets, in three variants (table names
``<variant>.thrust_idle`` etc.):

``tp1538`` (default)
    NASA TP-1538 Table VI exactly as printed: Mach 0.2..1.0, altitude 0..50,000 ft. **Mach below
    0.2 is clamped** (the Mach 0.2 row is used down to Mach 0), as is Mach above 1.0 and altitude
    outside 0..50,000 ft. Idle thrust is negative in 12 cells, as printed: it is a net thrust
    (gross minus ram drag), although the report only calls it "total instantaneous engine thrust"
    and applies it along body x with no moment.
``tp1538_mach0``
    The same tables plus the Mach 0 row of Stevens & Lewis (idle, military and maximum), which
    TP-1538 does not give. That row is flagged ``estimated`` in the table provenance: its origin is
    not documented. It changes thrust below Mach 0.2 only (e.g. maximum thrust at sea level,
    Mach 0.1: 20,710 lbf instead of the clamped 21,420 lbf).
``stevens_lewis``
    The Stevens & Lewis tables as transcribed in NASA's F16_prop.dml (used by the NESC check
    cases), including their Mach 0 row and their differences from Table VI: maximum thrust at
    Mach 0.8, sea level 28,070 lbf (Table VI: 26,070, confirmed by its SI column), at Mach 1.0,
    sea level 28,885 (Table VI: 28,886), at Mach 0.6, 50,000 ft 3,215.3 (Table VI: 3,215).

Power model
-----------
Stevens, Lewis & Johnson, "Aircraft Control and Simulation", 3rd ed., Wiley 2016 (2nd ed. Stevens &
Lewis 2003, ISBN 0-471-37145-9): the F-16 model listing, subprograms TGEAR, PDOT, RTAU and THRUST.

- Throttle gearing: commanded power ``P_c = 64.94 thtl`` for ``thtl <= 0.77`` and
  ``217.38 thtl - 117.38`` above (percent; 50 = military, 100 = maximum afterburner). The two
  pieces give 50.0038 and 50.0026 at ``thtl = 0.77``: a 0.0012 % step, kept as published.
- Power lag: ``dP/dt = (1/tau) (P_2 - P)`` where, with ``P`` the engine power level (the state):

  - command and state at or above military: ``P_2 = P_c``, ``1/tau = 5 1/s``;
  - command at or above military, state below: ``P_2 = 60``, ``1/tau = RTAU(60 - P)``;
  - command below military, state at or above: ``P_2 = 40``, ``1/tau = 5 1/s``;
  - both below military: ``P_2 = P_c``, ``1/tau = RTAU(P_c - P)``;

  with ``RTAU(dP) = 1.0`` for ``dP <= 25``, ``0.1`` for ``dP >= 50`` and ``1.9 - 0.036 dP``
  between (1/s; continuous). Large accelerations are slow (spool-up), decelerations below military
  are fast (``dP < 0`` gives 1.0).
- Thrust: ``T = T_idle + (T_mil - T_idle) P / 50`` for ``P < 50`` and
  ``T_mil + (T_max - T_mil) (P - 50) / 50`` above, each table interpolated bilinearly in Mach
  and altitude.

The compiled functions (``@njit``) take the state and the thrust tables packed as one
:class:`~highalpha.tables.TableSet` (tables :data:`IDLE`, :data:`MILITARY`, :data:`MAXIMUM`) so
that a numba-compiled simulation step can call them; :class:`F16Engine` is the validating Python
wrapper.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from highalpha.database import Database, load_database
from highalpha.tables import Table, TableSet, pack_tables
from highalpha.tables.lookup import gather_2, locate_axis, same_cells

__all__ = [
    "DATABASE_NAME",
    "IDLE",
    "MAXIMUM",
    "MAXIMUM_POWER",
    "MILITARY",
    "MILITARY_POWER",
    "PROPULSION_CHANNELS",
    "THRUST_LEVELS",
    "VARIANTS",
    "EngineError",
    "F16Engine",
    "commanded_power",
    "power_level_step",
    "power_rate",
    "power_rates",
    "reciprocal_time_constant",
    "throttle_for_power",
    "thrust_lbf",
]

#: Name of the bundled thrust database.
DATABASE_NAME = "f100_engine"
#: Recorded propulsion (name, unit), where no engine model is used: the propulsive force in body
#: axes and its moment about the c.g. (thrust, propeller torque, p-factor, gyroscopic moments).
PROPULSION_CHANNELS: tuple[tuple[str, str], ...] = (
    ("thrust_fx", "lbf"),
    ("thrust_fy", "lbf"),
    ("thrust_fz", "lbf"),
    ("thrust_l", "ft*lbf"),
    ("thrust_m", "ft*lbf"),
    ("thrust_n", "ft*lbf"),
)
#: Thrust-table variants of the database and what they are.
VARIANTS = {
    "tp1538": "NASA TP-1538 Table VI as printed; Mach clamped below 0.2",
    "tp1538_mach0": "TP-1538 Table VI plus the Stevens & Lewis Mach 0 row (estimated)",
    "stevens_lewis": "Stevens & Lewis tables as in NASA F16_prop.dml (NESC check cases)",
}
#: Table names within a variant, in the order idle, military, maximum.
THRUST_LEVELS = ("thrust_idle", "thrust_military", "thrust_maximum")
#: Indices of the three thrust tables in the packed :attr:`F16Engine.tables`.
IDLE, MILITARY, MAXIMUM = 0, 1, 2
#: Power level (percent) of military (maximum dry) thrust.
MILITARY_POWER = 50.0
#: Power level (percent) of maximum afterburner thrust.
MAXIMUM_POWER = 100.0


class EngineError(ValueError):
    """Bad engine input (throttle, power level, variant) or an engine database that does not fit."""


# -- power model (compiled) ----------------------------------------------------------------------
@numba.njit(cache=True)
def commanded_power(throttle):
    """Stevens & Lewis throttle gearing TGEAR: throttle 0..1 -> commanded power level (percent).

    A throttle outside 0..1 is clamped (the Python wrapper refuses it instead).
    """
    throttle = min(max(throttle, 0.0), 1.0)
    if throttle <= 0.77:
        return 64.94 * throttle
    return 217.38 * throttle - 117.38


@numba.njit(cache=True)
def reciprocal_time_constant(power_error):
    """Stevens & Lewis RTAU: 1/tau (1/s) for a power-level error ``P_2 - P`` (percent)."""
    if power_error <= 25.0:
        return 1.0
    if power_error >= 50.0:
        return 0.1
    return 1.9 - 0.036 * power_error


@numba.njit(cache=True)
def power_rate(power, commanded):
    """Stevens & Lewis PDOT: dP/dt (percent/s) of the engine power level ``power``."""
    if commanded >= MILITARY_POWER:
        if power >= MILITARY_POWER:
            target = commanded
            rate = 5.0
        else:
            target = 60.0
            rate = reciprocal_time_constant(target - power)
    else:
        if power >= MILITARY_POWER:
            target = 40.0
            rate = 5.0
        else:
            target = commanded
            rate = reciprocal_time_constant(target - power)
    return rate * (target - power)


@numba.njit(cache=True)
def power_rates(power, commanded, out):
    """:func:`power_rate` of the power level ``power`` for every level of ``commanded``, into
    ``out`` (one compiled call for a grid of commands instead of one call per command)."""
    for i in range(commanded.shape[0]):
        out[i] = power_rate(power, commanded[i])


@numba.njit(cache=True)
def power_level_step(power, commanded, dt):
    """One classical Runge-Kutta step of the power lag with the command held over ``dt`` (s)."""
    k1 = power_rate(power, commanded)
    k2 = power_rate(power + 0.5 * dt * k1, commanded)
    k3 = power_rate(power + 0.5 * dt * k2, commanded)
    k4 = power_rate(power + dt * k3, commanded)
    return power + dt * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0


@numba.njit(cache=True, inline="always", error_model="numpy")
def thrust_from_tables(power, altitude_ft, mach, ints, floats):
    """:func:`thrust_lbf` on the arrays of the packed thrust tables (allocates nothing).

    The cell of the military table serves the idle or maximum one when their axes are the same
    breakpoint sets with the same policies (the bundled database's are).
    """
    power = min(max(power, 0.0), MAXIMUM_POWER)
    i0, t0, _ = locate_axis(ints, floats, MILITARY, 0, mach)
    i1, t1, _ = locate_axis(ints, floats, MILITARY, 1, altitude_ft)
    military = gather_2(ints, floats, MILITARY, i0, t0, i1, t1)
    other = IDLE if power < MILITARY_POWER else MAXIMUM
    if not same_cells(ints, MILITARY, other):
        i0, t0, _ = locate_axis(ints, floats, other, 0, mach)
        i1, t1, _ = locate_axis(ints, floats, other, 1, altitude_ft)
    value = gather_2(ints, floats, other, i0, t0, i1, t1)
    if power < MILITARY_POWER:
        return value + (military - value) * power * 0.02
    return military + (value - military) * (power - MILITARY_POWER) * 0.02


@numba.njit(cache=True, error_model="numpy")
def thrust_lbf(power, altitude_ft, mach, tables):
    """Net thrust (lbf) at power level ``power`` (percent, clamped to 0..100), altitude, Mach.

    ``tables`` is :attr:`F16Engine.tables`; out-of-table Mach and altitude follow the tables'
    policy (clamp). A NaN input gives NaN.
    """
    return thrust_from_tables(power, altitude_ft, mach, tables.ints, tables.floats)


@numba.njit(cache=True, error_model="numpy")
def _thrust_many(power, altitude_ft, mach, ints, floats, out):
    for k in range(out.shape[0]):
        out[k] = thrust_from_tables(power[k], altitude_ft[k], mach[k], ints, floats)


@numba.njit(cache=True)
def _power_history(power0, commanded, dt):
    history = np.empty(commanded.shape[0] + 1)
    history[0] = power0
    for k in range(commanded.shape[0]):
        history[k + 1] = power_level_step(history[k], commanded[k], dt)
    return history


def throttle_for_power(power: float) -> float:
    """Throttle (0..1) whose gearing gives ``power`` percent: the inverse of TGEAR (for trim)."""
    if not 0.0 <= power <= MAXIMUM_POWER:
        raise EngineError(f"power level {power!r} is outside 0..100 percent")
    if power <= 64.94 * 0.77:
        return power / 64.94
    return (power + 117.38) / 217.38


# -- Python wrapper ------------------------------------------------------------------------------
def _check_range(name: str, values: NDArray[np.float64], low: float, high: float) -> None:
    bad = ~((values >= low) & (values <= high))
    if bad.any():
        first = float(values.ravel()[int(np.flatnonzero(bad.ravel())[0])])
        raise EngineError(f"{name} {first!r} is outside {low:g}..{high:g}")


class F16Engine:
    """F-16 engine: thrust tables of one variant, power lag and engine angular momentum.

    Parameters
    ----------
    database
        The engine thrust database; the bundled ``f100_engine`` when omitted.
    variant
        Which thrust tables to use: one of :data:`VARIANTS` (default ``"tp1538"``).
    angular_momentum
        Engine angular momentum about the body x axis (slug ft^2/s); TP-1538 holds it fixed at
        160 slug ft^2/s.

    Examples
    --------
    >>> engine = F16Engine()
    >>> engine.thrust(50.0, 0.0, 0.2)  # military, sea level, Mach 0.2 (Table VI: 12,680 lbf)
    12680.0
    """

    def __init__(
        self,
        database: Database | None = None,
        variant: str = "tp1538",
        angular_momentum: float = 160.0,
    ) -> None:
        if variant not in VARIANTS:
            raise EngineError(f"unknown thrust variant {variant!r}; use one of {sorted(VARIANTS)}")
        self.database = database if database is not None else load_database(DATABASE_NAME)
        missing = [
            f"{variant}.{level}"
            for level in THRUST_LEVELS
            if f"{variant}.{level}" not in self.database.tables
        ]
        if missing:
            raise EngineError(f"engine database {self.database.name!r} has no table {missing[0]!r}")
        self.variant = variant
        self.angular_momentum = float(angular_momentum)
        self.thrust_tables: tuple[Table, Table, Table] = tuple(  # type: ignore[assignment]
            self.database.tables[f"{variant}.{level}"] for level in THRUST_LEVELS
        )
        for table in self.thrust_tables:
            if table.variables != ("mach", "altitude") or table.unit != "lbf":
                raise EngineError(
                    f"table {table.name!r}: expected axes (mach, altitude) in lbf, got "
                    f"{table.variables} in {table.unit!r}"
                )
        #: The thrust tables packed for compiled code (:data:`IDLE`, :data:`MILITARY`,
        #: :data:`MAXIMUM`).
        self.tables: TableSet = pack_tables(self.thrust_tables)

    def __repr__(self) -> str:
        return f"F16Engine(variant={self.variant!r}, database={self.database.version!r})"

    @property
    def mach_range(self) -> tuple[float, float]:
        """Mach numbers covered by the tables (outside: clamped)."""
        values = self.thrust_tables[0].axes[0].values
        return float(values[0]), float(values[-1])

    @property
    def altitude_range_ft(self) -> tuple[float, float]:
        """Altitudes covered by the tables (ft; outside: clamped)."""
        values = self.thrust_tables[0].axes[1].values
        return float(values[0]), float(values[-1])

    def in_table_range(self, altitude_ft: ArrayLike, mach: ArrayLike) -> NDArray[np.bool_]:
        """True where the point is inside the tables, False where the lookup clamps."""
        altitude, mach_array = np.broadcast_arrays(
            np.asarray(altitude_ft, float), np.asarray(mach, float)
        )
        low_h, high_h = self.altitude_range_ft
        low_m, high_m = self.mach_range
        return (
            (altitude >= low_h)
            & (altitude <= high_h)
            & (mach_array >= low_m)
            & (mach_array <= high_m)
        )

    def thrust(
        self, power: ArrayLike, altitude_ft: ArrayLike, mach: ArrayLike
    ) -> NDArray[np.float64] | float:
        """Net thrust (lbf) at power level (percent 0..100), altitude (ft) and Mach, broadcast.

        Mach and altitude outside the tables are clamped (see :meth:`in_table_range`).
        """
        arrays = np.broadcast_arrays(
            np.asarray(power, float), np.asarray(altitude_ft, float), np.asarray(mach, float)
        )
        _check_range("power level", arrays[0], 0.0, MAXIMUM_POWER)
        for name, values in (("altitude", arrays[1]), ("Mach", arrays[2])):
            if not np.all(np.isfinite(values)):
                raise EngineError(f"{name} must be finite")
        shape = arrays[0].shape
        flat = [np.ascontiguousarray(a).ravel() for a in arrays]
        out = np.empty(flat[0].size)
        _thrust_many(flat[0], flat[1], flat[2], self.tables.ints, self.tables.floats, out)
        if not shape:
            return float(out[0])
        return out.reshape(shape)

    @staticmethod
    def commanded_power(throttle: ArrayLike) -> NDArray[np.float64] | float:
        """Throttle gearing: throttle 0..1 -> commanded power level (percent)."""
        array = np.asarray(throttle, float)
        _check_range("throttle", array, 0.0, 1.0)
        result = np.where(array <= 0.77, 64.94 * array, 217.38 * array - 117.38)
        return float(result) if result.ndim == 0 else result

    @staticmethod
    def power_rate(power: float, throttle: float) -> float:
        """dP/dt (percent/s) at power level ``power`` with the throttle at ``throttle``."""
        _check_range("power level", np.asarray(power, float), 0.0, MAXIMUM_POWER)
        return float(power_rate(float(power), F16Engine.commanded_power(float(throttle))))

    @staticmethod
    def power_history(power0: float, throttle: ArrayLike, dt: float) -> NDArray[np.float64]:
        """Power level after each of ``len(throttle)`` RK4 steps of ``dt`` s (first entry: power0).

        ``throttle[k]`` is held over step ``k``.
        """
        if not dt > 0.0:
            raise EngineError(f"time step must be positive, got {dt!r}")
        _check_range("power level", np.asarray(power0, float), 0.0, MAXIMUM_POWER)
        commanded = np.atleast_1d(np.asarray(F16Engine.commanded_power(throttle), float))
        return _power_history(float(power0), np.ascontiguousarray(commanded), float(dt))
