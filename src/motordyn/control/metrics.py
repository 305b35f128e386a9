"""Controller performance metrics over simulated trajectories (pure numpy, batch-aware).

Conventions shared by every function:

* ``t`` -- sample times, shape (T,), strictly increasing, uniform or not [s].
* ``e`` -- joint error ``q - q_ref``, shape (T, n) or (T, B, n) [rad].
* ``u`` -- control torques, shape (T, m) or (T, B, m) [N·m].
* ``‖·‖`` is the Euclidean norm over joints; integrals use the trapezoid rule over ``t``.
* A metric is a float for unbatched input and an array of shape (B,) for batched input.
* Times are measured from ``t[0]``.

Invalid input (wrong shape, non-finite values, non-increasing ``t``) raises ``ValueError``
naming the argument and the expected shape.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["error_norm", "settling_time", "overshoot", "steady_state_error", "rms_error",
           "max_error", "iae", "control_effort", "chattering", "max_abs_u", "summary",
           "to_json_safe", "UNITS", "BAND", "WINDOW"]

#: unit of each :func:`summary` metric, for revolute joints (a prismatic joint's error is in
#: m and its force in N)
UNITS = {"final_error": "rad", "rms_error": "rad", "max_error": "rad", "settling_time": "s",
         "overshoot": "%", "steady_state_error": "rad", "iae": "rad·s",
         "control_effort": "N²·m²·s", "chattering": "N·m/s", "max_abs_u": "N·m"}
#: :func:`summary`'s settling band (of ``‖e(0)‖``) and steady-state window (of the duration)
BAND, WINDOW = 0.02, 0.1


def _traj(x, name):
    x = np.asarray(x, dtype=float)
    if x.ndim not in (2, 3) or x.size == 0:
        raise ValueError(f"{name} must have shape (T, n) or (T, B, n), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite, shape (T, n) or (T, B, n)")
    return x


def _time(t, T):
    t = np.asarray(t, dtype=float)
    if t.shape != (T,) or T < 2:
        raise ValueError(f"t must have shape (T,) = ({T},) with T >= 2, got {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"t must be finite and strictly increasing, shape ({T},)")
    return t


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


def _trapz(y, t):
    dt = np.diff(t).reshape((-1,) + (1,) * (y.ndim - 1))
    return np.sum(0.5 * (y[1:] + y[:-1]) * dt, axis=0)


def error_norm(e):
    """Euclidean norm of the error over joints.

    Parameters
    ----------
    e : array_like, shape (T, n) or (T, B, n)
        Joint error [rad].

    Returns
    -------
    ndarray, shape (T,) or (T, B)
        ``‖e(t)‖`` [rad].
    """
    return np.linalg.norm(_traj(e, "e"), axis=-1)


def settling_time(t, e, band=BAND):
    """First time after which ``‖e‖`` stays within ``band · ‖e(0)‖`` until the end.

    If ``‖e(0)‖ = 0`` the band is absolute: ``band`` [rad]. The result is the first sample
    time (minus ``t[0]``) from which every later sample is in band, so it is exact to grid
    precision; 0 if the run is in band throughout.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times [s].
    e : array_like, shape (T, n) or (T, B, n)
        Joint error [rad].
    band : float, optional
        Relative band, default 0.02 (2 %) [-], or absolute band [rad] when ``‖e(0)‖ = 0``.

    Returns
    -------
    float or ndarray, shape (B,)
        Settling time [s]; ``inf`` if the last sample is out of band.
    """
    if not band > 0:
        raise ValueError(f"band must be > 0, got {band}")
    r = error_norm(e)
    return _out(_settling(_time(t, len(r)), r, band))


def _settling(t, r, band):
    """:func:`settling_time` of the error norms ``r`` (T,) or (T, B) on the validated ``t``."""
    limit = np.where(r[0] > 0, band * r[0], band)
    outside = r > limit
    last = len(r) - 1 - np.argmax(outside[::-1], axis=0)   # last out-of-band sample
    settled = t[np.minimum(last + 1, len(r) - 1)] - t[0]
    return np.where(~outside.any(axis=0), 0.0, np.where(last == len(r) - 1, np.inf, settled))


def overshoot(e):
    """Largest excursion past zero, opposite to the initial error, as a percentage.

    For joint ``j`` this is ``100 · max_t(-sign(e_j(0)) e_j(t))⁺ / |e_j(0)|``. A joint with
    ``e_j(0) = 0`` has no direction: its excursion is ``max_t |e_j(t)|`` and it is
    normalised by 1 rad instead (100 % = 1 rad). The maximum over joints is reported.

    Parameters
    ----------
    e : array_like, shape (T, n) or (T, B, n)
        Joint error [rad].

    Returns
    -------
    float or ndarray, shape (B,)
        Overshoot [%], >= 0.
    """
    e = np.ascontiguousarray(_traj(e, "e"))          # extremes over time: fastest time-major, exact
    e0 = e[0]
    # max_t(-sign(e0) e) is -min_t e where e0 > 0 and max_t e where e0 < 0 (exactly)
    past = np.where(e0 > 0, -e.min(axis=0), e.max(axis=0))
    if not np.all(e0 != 0):
        past = np.where(e0 != 0, past, np.abs(e).max(axis=0))
    ref = np.where(e0 != 0, np.abs(e0), 1.0)
    return _out(100.0 * np.max(past.clip(min=0) / ref, axis=-1))


def steady_state_error(t, e, window=WINDOW):
    """Time average of ``‖e‖`` over the last ``window`` fraction of the run.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times [s].
    e : array_like, shape (T, n) or (T, B, n)
        Joint error [rad].
    window : float, optional
        Fraction of the duration ``t[-1] - t[0]``, in (0, 1], default 0.1 [-].

    Returns
    -------
    float or ndarray, shape (B,)
        Mean error norm [rad]; ``‖e(t[-1])‖`` if the window holds a single sample.
    """
    if not 0 < window <= 1:
        raise ValueError(f"window must be in (0, 1], got {window}")
    r = error_norm(e)
    return _out(_steady(_time(t, len(r)), r, window))


def _steady(t, r, window):
    """:func:`steady_state_error` of the error norms ``r`` on the validated ``t``."""
    keep = t >= t[-1] - window * (t[-1] - t[0])
    if keep.sum() < 2:
        return r[-1]
    return _trapz(r[keep], t[keep]) / (t[-1] - t[keep][0])


def rms_error(t, e):
    """Root mean square error, ``sqrt(∫‖e‖² dt / (t[-1] - t[0]))``.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times [s].
    e : array_like, shape (T, n) or (T, B, n)
        Joint error [rad].

    Returns
    -------
    float or ndarray, shape (B,)
        RMS error norm [rad].
    """
    r = error_norm(e)
    return _out(_rms(_time(t, len(r)), r))


def _rms(t, r):
    """:func:`rms_error` of the error norms ``r`` on the validated ``t``."""
    return np.sqrt(_trapz(r**2, t) / (t[-1] - t[0]))


def max_error(e):
    """Maximum over time of ``‖e‖``.

    Parameters
    ----------
    e : array_like, shape (T, n) or (T, B, n)
        Joint error [rad].

    Returns
    -------
    float or ndarray, shape (B,)
        Peak error norm [rad].
    """
    return _out(error_norm(e).max(axis=0))


def iae(t, e):
    """Integral of the absolute error, ``∫‖e‖ dt``.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times [s].
    e : array_like, shape (T, n) or (T, B, n)
        Joint error [rad].

    Returns
    -------
    float or ndarray, shape (B,)
        IAE [rad·s].
    """
    r = error_norm(e)
    return _out(_trapz(r, _time(t, len(r))))


def control_effort(t, u):
    """Control effort ``∫‖u‖² dt``.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times [s].
    u : array_like, shape (T, m) or (T, B, m)
        Control torques [N·m].

    Returns
    -------
    float or ndarray, shape (B,)
        Effort [N²·m²·s].
    """
    u = _traj(u, "u")
    return _out(_trapz(np.sum(u**2, axis=-1), _time(t, len(u))))


def chattering(t, u, per_joint=False):
    """Total variation of ``u`` per second, ``Σ_k ‖u_{k+1} - u_k‖₁ / (t[-1] - t[0])``.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times [s].
    u : array_like, shape (T, m) or (T, B, m)
        Control torques [N·m].
    per_joint : bool, optional
        Each joint's own total variation per second instead of their sum: that of
        ``u[:, j:j + 1]`` for a single run (T, m), of each run's ``u[:, b, j:j + 1]`` on its
        own for a batch.  Default False.

    Returns
    -------
    float or ndarray, shape (B,)
        Chattering [N·m/s], summed over joints; with ``per_joint``, an ndarray of shape
        (m,) or (B, m).
    """
    u = _traj(u, "u")
    t = _time(t, len(u))
    variation = np.abs(np.diff(u, axis=0))
    if per_joint:              # each joint's steps in one contiguous row: summed as on its own
        return np.ascontiguousarray(np.moveaxis(variation, 0, -1)).sum(axis=-1) / (t[-1] - t[0])
    return _out(variation.sum(axis=(0, -1)) / (t[-1] - t[0]))


def max_abs_u(u):
    """Peak ``|u|`` over time and joints.

    Parameters
    ----------
    u : array_like, shape (T, m) or (T, B, m)
        Control torques [N·m].

    Returns
    -------
    float or ndarray, shape (B,)
        Largest absolute torque [N·m].
    """
    return _out(np.abs(_traj(u, "u")).max(axis=(0, -1)))


def summary(t, e, u):
    """All metrics at default settings, as a JSON-friendly dict.

    Parameters
    ----------
    t : array_like, shape (T,)
        Sample times [s].
    e : array_like, shape (T, n) or (T, B, n)
        Joint error [rad].
    u : array_like, shape (T, m) or (T, B, m)
        Control torques [N·m]; same leading shape (T,) or (T, B) as ``e``.

    Returns
    -------
    dict
        Keys ``final_error`` [rad], ``rms_error`` [rad], ``max_error`` [rad],
        ``settling_time`` [s], ``overshoot`` [%], ``steady_state_error`` [rad],
        ``iae`` [rad·s], ``control_effort`` [N²·m²·s], ``chattering`` [N·m/s],
        ``max_abs_u`` [N·m] (:data:`UNITS`). Values are floats (unbatched) or lists of B floats. A run that
        never settles has ``settling_time = float('inf')``, which strict JSON cannot encode:
        pass the dict through :func:`to_json_safe` first to map it to ``null``.
    """
    e, u = _traj(e, "e"), _traj(u, "u")
    if u.shape[:-1] != e.shape[:-1]:
        lead = ", ".join(map(str, e.shape[:-1]))
        raise ValueError(f"u must have shape ({lead}, m) to match e, got {u.shape}")
    r = error_norm(e)                                  # once, for every metric below
    t = _time(t, len(r))
    values = {
        "final_error": _out(r[-1]),
        "rms_error": _out(_rms(t, r)),
        "max_error": _out(r.max(axis=0)),
        "settling_time": _out(_settling(t, r, BAND)),
        "overshoot": overshoot(e),
        "steady_state_error": _out(_steady(t, r, WINDOW)),
        "iae": _out(_trapz(r, t)),
        "control_effort": control_effort(t, u),
        "chattering": chattering(t, u),
        "max_abs_u": max_abs_u(u),
    }
    return {k: v if isinstance(v, float) else v.tolist() for k, v in values.items()}


def to_json_safe(d):
    """Copy of ``d`` with every non-finite float (inf, nan) replaced by ``None``, recursively.

    Numpy scalars become Python numbers and dict keys strings.

    Parameters
    ----------
    d : dict, list, tuple or scalar
        Nested containers, e.g. the output of :func:`summary`.

    Returns
    -------
    same structure (tuples become lists)
        Safe for ``json.dumps(..., allow_nan=False)``.
    """
    if isinstance(d, dict):
        return {str(k): to_json_safe(v) for k, v in d.items()}
    if isinstance(d, (list, tuple)):
        return [to_json_safe(v) for v in d]
    if isinstance(d, (float, np.floating)):
        return float(d) if math.isfinite(d) else None
    if isinstance(d, np.integer):
        return int(d)
    return d
