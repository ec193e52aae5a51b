"""Fixed-step integrators for compiled simulations: RK4 (the default), forward Euler, AB2.

The derivative is any numba-compiled function with the signature::

    derivative(t: float, x: float64[:], args, out: float64[:]) -> None

that writes ``dx/dt`` into ``out``; ``args`` is anything numba can type (usually a tuple of
arrays and floats: vehicle data, inputs, scratch buffers).  Two ways to use it:

1. **Inside your own compiled step** (fastest, and cacheable): call the step kernel with the
   derivative as an argument from a ``@njit(cache=True)`` function that names the derivative as a
   global::

       @numba.njit(cache=True, error_model="numpy", inline="always")
       def my_derivative(t, x, args, out):
           ...

       @numba.njit(cache=True, error_model="numpy")
       def simulate(x0, dt, n, args):
           work = rk4_workspace(x0.size)
           x = x0.copy()
           for i in range(n):
               rk4_step(my_derivative, i * dt, x, dt, args, work, x)
           return x

2. **Factories** :func:`make_integrator` and :func:`make_batch_integrator` build a complete
   compiled time loop (single vehicle, or many vehicles over ``numba.prange``) around a given
   derivative.  They are closures, so numba compiles them once per process (no disk cache).

Why the kernels are written as they are (the figures: ``docs/validation/dynamics.md``):

- The step kernels are ``inline="always"`` and so should the derivative be: numba then splices
  them into the caller at the IR level.  A derivative that stays a real call pays the reference
  counting of its array arguments on every RK4 step; and a dispatcher passed to a *non-inlined*
  function defeats ``cache=True`` (its type is unique to the process), while the inlined form
  caches normally.
- ``error_model="numpy"`` (division by zero gives inf/NaN instead of raising) removes a branch per
  division.  It is also what a ``prange`` batch needs: one vehicle's NaN must not abort the
  others.
- Workspaces are tuples of 1-D arrays, not one 2-D array: row views created inside the step cost
  more than the step's arithmetic.
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np

__all__ = [
    "INTEGRATION_METHODS",
    "UnknownIntegrationMethod",
    "ab2_step",
    "euler_step",
    "make_batch_integrator",
    "make_integrator",
    "rk4_step",
    "rk4_workspace",
]

INTEGRATION_METHODS = ("rk4", "euler", "ab2")


class UnknownIntegrationMethod(ValueError):
    """Integration method not in :data:`INTEGRATION_METHODS`."""


@numba.njit(cache=True, error_model="numpy")
def rk4_workspace(
    n_states: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Scratch arrays for :func:`rk4_step` (also enough for :func:`euler_step`, :func:`ab2_step`).

    Returns
    -------
    tuple of numpy.ndarray
        Five arrays of ``n_states`` float64: ``k1, k2, k3, k4, x_stage``.
    """
    return (
        np.empty(n_states),
        np.empty(n_states),
        np.empty(n_states),
        np.empty(n_states),
        np.empty(n_states),
    )


@numba.njit(cache=True, error_model="numpy", inline="always")
def rk4_step(derivative, t, x, dt, args, workspace, x_next):
    """One classical fourth-order Runge-Kutta step.

    Parameters
    ----------
    derivative : numba dispatcher
        ``derivative(t, x, args, out)``.
    t : float
        Time at the start of the step, s.
    x : numpy.ndarray
        State at ``t``.
    dt : float
        Step, s.
    args : any numba-typeable object
        Passed through to ``derivative``.
    workspace : tuple
        From :func:`rk4_workspace`; must not share memory with ``x`` or ``x_next``.
    x_next : numpy.ndarray
        Receives the state at ``t + dt``; may be ``x`` itself (in-place step).
    """
    k1, k2, k3, k4, stage = workspace
    n = x.size
    half = 0.5 * dt
    derivative(t, x, args, k1)
    for i in range(n):
        stage[i] = x[i] + half * k1[i]
    derivative(t + half, stage, args, k2)
    for i in range(n):
        stage[i] = x[i] + half * k2[i]
    derivative(t + half, stage, args, k3)
    for i in range(n):
        stage[i] = x[i] + dt * k3[i]
    derivative(t + dt, stage, args, k4)
    sixth = dt / 6.0
    for i in range(n):
        x_next[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


@numba.njit(cache=True, error_model="numpy", inline="always")
def euler_step(derivative, t, x, dt, args, workspace, x_next):
    """One forward-Euler step (first order); arguments as :func:`rk4_step`."""
    k1 = workspace[0]
    derivative(t, x, args, k1)
    for i in range(x.size):
        x_next[i] = x[i] + dt * k1[i]


@numba.njit(cache=True, error_model="numpy", inline="always")
def ab2_step(derivative, t, x, dt, args, previous_derivative, have_previous, workspace, x_next):
    """One second-order Adams-Bashforth step: ``x + dt (3/2 f_n - 1/2 f_(n-1))``.

    One derivative evaluation per step.  ``previous_derivative`` holds ``f_(n-1)`` on entry (used
    only when ``have_previous`` is true; otherwise the step is forward Euler, the usual start)
    and ``f_n`` on exit, ready for the next step.  Not self-starting to second order and not
    suited to discontinuous inputs (a step input excites its parasitic root); use RK4 unless the
    derivative is too expensive for four evaluations.
    """
    k1 = workspace[0]
    derivative(t, x, args, k1)
    n = x.size
    if have_previous:
        for i in range(n):
            x_next[i] = x[i] + dt * (1.5 * k1[i] - 0.5 * previous_derivative[i])
    else:
        for i in range(n):
            x_next[i] = x[i] + dt * k1[i]
    for i in range(n):
        previous_derivative[i] = k1[i]


def _check_method(method: str) -> None:
    if method not in INTEGRATION_METHODS:
        raise UnknownIntegrationMethod(
            f"integration method must be one of {INTEGRATION_METHODS}, got {method!r}"
        )


def make_integrator(derivative: Callable, method: str = "rk4") -> Callable:
    """Compiled fixed-step time loop for one state vector.

    Parameters
    ----------
    derivative : numba dispatcher
        ``derivative(t, x, args, out)``.
    method : {"rk4", "euler", "ab2"}
        Integration method.

    Returns
    -------
    callable
        ``integrate(t0, x0, dt, n_steps, args, record_every) -> (times, states)``, compiled on
        first call: ``times`` has ``n_steps // record_every + 1`` entries starting at ``t0``
        (``t0 + k record_every dt`` computed by multiplication, so there is no drift in time),
        ``states`` the matching rows.  ``record_every`` must be >= 1.
    """
    _check_method(method)
    use_rk4 = method == "rk4"
    use_ab2 = method == "ab2"

    @numba.njit(error_model="numpy")
    def integrate(t0, x0, dt, n_steps, args, record_every):
        n = x0.size
        n_records = n_steps // record_every + 1
        times = np.empty(n_records)
        states = np.empty((n_records, n))
        x = x0.astype(np.float64)
        workspace = rk4_workspace(n)
        previous = np.zeros(n)
        times[0] = t0
        states[0] = x
        record = 1
        for step in range(n_steps):
            t = t0 + step * dt
            if use_rk4:
                rk4_step(derivative, t, x, dt, args, workspace, x)
            elif use_ab2:
                ab2_step(derivative, t, x, dt, args, previous, step > 0, workspace, x)
            else:
                euler_step(derivative, t, x, dt, args, workspace, x)
            if (step + 1) % record_every == 0:
                times[record] = t0 + (step + 1) * dt
                for i in range(n):
                    states[record, i] = x[i]
                record += 1
        return times, states

    return integrate


def make_batch_integrator(derivative: Callable, method: str = "rk4") -> Callable:
    """Compiled fixed-step time loop for many vehicles in parallel (``numba.prange``).

    Each vehicle ``k`` is integrated with ``derivative(t, x, (shared_args, vehicle_params[k]),
    out)``: ``shared_args`` is common to all vehicles (read-only!), ``vehicle_params`` a 2-D array
    with one row per vehicle (masses, gains, inputs...).  Vehicles run independently, one thread
    each at a time, with their own workspaces.

    Parameters
    ----------
    derivative : numba dispatcher
        As for :func:`make_integrator`, with the ``args`` tuple described above.
    method : {"rk4", "euler", "ab2"}
        Integration method.

    Returns
    -------
    callable
        ``integrate_batch(t0, states0, dt, n_steps, shared_args, vehicle_params, record_every)
        -> (times, states)`` with ``states0`` of shape ``(n_vehicles, n_states)`` and ``states``
        of shape ``(n_vehicles, n_records, n_states)``.
    """
    _check_method(method)
    use_rk4 = method == "rk4"
    use_ab2 = method == "ab2"

    @numba.njit(parallel=True, error_model="numpy")
    def integrate_batch(t0, states0, dt, n_steps, shared_args, vehicle_params, record_every):
        n_vehicles, n = states0.shape
        n_records = n_steps // record_every + 1
        times = np.empty(n_records)
        for record in range(n_records):
            times[record] = t0 + record * record_every * dt
        states = np.empty((n_vehicles, n_records, n))
        for vehicle in numba.prange(n_vehicles):
            x = states0[vehicle].copy()
            workspace = rk4_workspace(n)
            previous = np.zeros(n)
            args = (shared_args, vehicle_params[vehicle])
            for i in range(n):
                states[vehicle, 0, i] = x[i]
            record = 1
            for step in range(n_steps):
                t = t0 + step * dt
                if use_rk4:
                    rk4_step(derivative, t, x, dt, args, workspace, x)
                elif use_ab2:
                    ab2_step(derivative, t, x, dt, args, previous, step > 0, workspace, x)
                else:
                    euler_step(derivative, t, x, dt, args, workspace, x)
                if (step + 1) % record_every == 0:
                    for i in range(n):
                        states[vehicle, record, i] = x[i]
                    record += 1
        return times, states

    return integrate_batch
