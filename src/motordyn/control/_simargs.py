"""Argument checks of :func:`motordyn.control.simulate.simulate` (shared with
:meth:`motordyn.app.presets.Experiment.run`): each refusal is a ValueError naming the argument."""

from __future__ import annotations

import numpy as np


def check_saturation(saturation, n, name="saturation"):
    """``None``, or the actuator limit as an ``(n,)`` array of positive finite values."""
    if saturation is None:
        return None
    s = _floats(saturation, name)
    if s.ndim > 1 or (s.ndim == 1 and s.shape != (n,)) or not np.all(np.isfinite(s) & (s > 0)):
        raise ValueError(f"{name}: expected a positive limit (N·m), scalar or shape ({n},), "
                         f"got {saturation!r}")
    return np.broadcast_to(s, (n,))


def check_noise(noise, name="noise_std"):
    """The noise standard deviations on ``q`` and ``q̇``, shape (2,), finite and >= 0."""
    nz = _floats(noise, name)
    if nz.ndim > 1 or nz.size not in (1, 2) or not np.all(np.isfinite(nz) & (nz >= 0)):
        raise ValueError(f"{name}: expected a non-negative standard deviation, or two "
                         f"(on q and q̇), got {noise!r}")
    return np.broadcast_to(nz, (2,))


def _floats(x, name):
    arr = np.asarray(x)
    if arr.dtype.kind not in "biuf":
        raise ValueError(f"{name}: expected real numbers, got {x!r}")
    return arr.astype(float)


def multiple(value, dt, name):
    """``value / dt`` as a positive integer (``None`` → 1), refusing anything else."""
    if value is None:
        return 1
    k = round(value / dt) if isinstance(value, (int, float, np.number)) and np.isfinite(value) else 0
    if k < 1 or abs(k * dt - value) > 1e-9 * dt:
        raise ValueError(f"{name}: expected a positive multiple of dt = {dt}, got {value!r}")
    return int(k)


def record_every_steps(record_every, record_dt, dt):
    if record_every is not None and record_dt is not None:
        raise ValueError("record_every, record_dt: give one of them, not both")
    if record_every is None:
        return multiple(record_dt, dt, "record_dt")
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise ValueError(f"record_every: expected a positive integer (steps), got {record_every!r}")
    return int(record_every)


def check_scalars(max_velocity, seed):
    if not (isinstance(max_velocity, (int, float, np.number)) and max_velocity > 0):
        raise ValueError(f"max_velocity: expected a positive bound (rad/s, may be inf), got {max_velocity!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ValueError(f"seed: expected a non-negative integer, got {seed!r}")


def torques(u, B, n, actuated=None):
    """The controller's output as a real ``(B, n)`` float array (``(n,)`` if ``B = 1``), or a ValueError.

    With ``actuated`` (bool, (n,)), a nonzero torque on a coordinate that takes none (a
    floating base) is refused.
    """
    arr = np.asarray(u)
    if arr.dtype.kind == "c":
        raise ValueError("controller: returned complex torques; expected real values")
    if B == 1 and arr.shape == (n,):      # one run: a single torque vector is unambiguous
        arr = arr[None]
    if arr.dtype.kind not in "biuf" or arr.shape != (B, n):
        what = "None" if u is None else f"{type(u).__name__} of shape {arr.shape}"
        raise ValueError(f"controller: expected torques of shape ({B}, {n}) (the batch), got {what}")
    if actuated is not None and not actuated.all() and np.any(arr[:, ~actuated] != 0):
        raise ValueError(f"controller: nonzero torque on the {int((~actuated).sum())} coordinates that take "
                         "none (the floating base): return 0 there")
    return arr.astype(float, copy=False)
