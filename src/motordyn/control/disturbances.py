"""Matched disturbances: torques added to the plant's input, ``d(t, q, v) -> (B, n)``.

A *matched* disturbance enters through the same channel as the control, ``M q̈ + C q̇ + g =
τ + d`` (the ``h(x1, x2, t)`` of Eq. 122 is ``-M⁻¹ d``), so the integral sliding mode of
Sect. 7.4 can cancel it.  Disturbances compose with ``+``:

>>> import numpy as np
>>> from motordyn.control.disturbances import Step, Sine, matched
>>> d = Step(0.3, t0=1.0) + Sine(0.2, omega=2 * np.pi)
>>> d(1.25, np.zeros((1, 2)), np.zeros((1, 2))).round(3)
array([[0.5, 0.5]])

Pass one to :func:`motordyn.control.simulate.simulate` (``disturbance=``) or to
:meth:`motordyn.app.presets.Experiment.run`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Disturbance", "Step", "Sine", "Sum", "matched", "resolve",
           "MATCHED_STEP", "MATCHED_STEP_TIME", "MATCHED_SINE", "MATCHED_FREQUENCY"]

#: amplitude (N·m) and onset (s) of the step in :func:`matched`
MATCHED_STEP, MATCHED_STEP_TIME = 0.3, 1.0
#: amplitude (N·m) and frequency (Hz) of the sinusoid in :func:`matched`
MATCHED_SINE, MATCHED_FREQUENCY = 0.2, 1.0


def _amplitude(x, name):
    x = np.asarray(x, dtype=float)
    if x.ndim > 1 or not np.all(np.isfinite(x)):
        raise ValueError(f"{name}: expected a finite scalar or a vector of shape (n,), got {x!r}")
    return x


def _per_time(d, times, n):
    """``d(t, q, v)`` at ``q = v = 0`` for each of ``times``, as (T, n) rows."""
    zeros = np.zeros((1, n))
    return np.array([d(t, zeros, zeros)[0] for t in times], dtype=float).reshape(len(times), n)


class Disturbance:
    """Base class: a torque ``d(t, q, v)`` of the shape of ``v``; supports ``d1 + d2``."""

    def torque(self, t):
        """The torque at time ``t``.

        Parameters
        ----------
        t : float
            Time (s).

        Returns
        -------
        float or ndarray, shape (n,)
            Torque (N·m or N).
        """
        raise NotImplementedError

    def __call__(self, t, q, v):
        """Disturbance torque at time ``t`` (s) for the state ``q``, ``v`` (shapes (B, nq), (B, nv)).

        Returns
        -------
        ndarray, shape of ``v``
            Torque (N·m for revolute joints, N for prismatic ones).
        """
        v = np.asarray(v, dtype=float)              # a torque lives where v does (nv: a floating base has nq > nv)
        d = np.asarray(self.torque(t), dtype=float)
        if d.ndim == 1 and v.shape[-1] != d.shape[0]:
            raise ValueError(f"disturbance: amplitude has {d.shape[0]} entries, the robot "
                             f"has n = {v.shape[-1]} velocity coordinates")
        return np.broadcast_to(d, v.shape).copy()

    def sampled(self, times, n):
        """The torques at ``times`` of a disturbance of time only, one row per time.

        Parameters
        ----------
        times : array_like, shape (T,)
            Times (s).
        n : int
            Number of joints.

        Returns
        -------
        ndarray, shape (T, n)
            Row ``k`` is ``self(times[k], q, v)`` at ``q = v = 0`` (N·m or N), bit for bit;
            :class:`Step` and :class:`Sine` evaluate all the times at once.
        """
        return _per_time(self, times, n)

    def _rows(self, torques, times, n):
        """``torques`` (T, 1) or (T, n) at ``times`` as (T, n), refused as :meth:`__call__` refuses."""
        if len(times):
            self(times[0], np.zeros((1, n)), np.zeros((1, n)))     # the amplitude's width check
        return np.broadcast_to(torques, (len(times), n)).copy()

    def __add__(self, other):
        if not callable(other):
            return NotImplemented
        return Sum(self, other)

    def __radd__(self, other):
        if isinstance(other, (int, float)) and other == 0:     # sum([d1, d2]) works
            return self
        if not callable(other):
            return NotImplemented
        return Sum(other, self)


class Step(Disturbance):
    """A step ``d(t) = A`` for ``t >= t0``, 0 before.

    Parameters
    ----------
    amplitude : float or array_like, shape (n,)
        ``A``, per joint or the same on every joint (N·m or N).
    t0 : float, optional
        Onset time (s), default 0.
    """

    def __init__(self, amplitude, t0=0.0):
        self.amplitude, self.t0 = _amplitude(amplitude, "amplitude"), float(t0)

    def torque(self, t):
        return self.amplitude * (1.0 if t >= self.t0 else 0.0)

    def sampled(self, times, n):
        times = np.asarray(times, dtype=float)
        return self._rows(self.amplitude * np.where(times >= self.t0, 1.0, 0.0)[:, None], times, n)

    def __repr__(self):
        return f"Step({self.amplitude.tolist()}, t0={self.t0:g})"


class Sine(Disturbance):
    """A sinusoid ``d(t) = A sin(ω t + φ)``.

    Parameters
    ----------
    amplitude : float or array_like, shape (n,)
        ``A`` (N·m or N).
    omega : float or array_like, shape (n,)
        Angular frequency ``ω`` (rad/s); ``2π f`` for a frequency ``f`` in Hz.
    phase : float or array_like, shape (n,), optional
        ``φ`` (rad), default 0.
    """

    def __init__(self, amplitude, omega, phase=0.0):
        self.amplitude = _amplitude(amplitude, "amplitude")
        self.omega, self.phase = _amplitude(omega, "omega"), _amplitude(phase, "phase")

    def torque(self, t):
        return self.amplitude * np.sin(self.omega * t + self.phase)

    def sampled(self, times, n):
        times = np.asarray(times, dtype=float)
        return self._rows(self.amplitude * np.sin(self.omega * times[:, None] + self.phase), times, n)

    def __repr__(self):
        return (f"Sine({self.amplitude.tolist()}, omega={self.omega.tolist()}, "
                f"phase={self.phase.tolist()})")


class Sum(Disturbance):
    """The sum of disturbances (any callables ``d(t, q, v)``), also written ``d1 + d2``.

    Parameters
    ----------
    *ds : callable
        Each ``d(t, q, v) -> (B, n)`` torque (N·m or N).
    """

    def __init__(self, *ds):
        for d in ds:
            if not callable(d):
                raise ValueError(f"Sum: expected callables d(t, q, v), got {d!r}")
        self.terms = tuple(d for s in ds for d in (s.terms if isinstance(s, Sum) else (s,)))

    def __call__(self, t, q, v):
        out = np.zeros(np.shape(v))
        for d in self.terms:
            out = out + d(t, q, v)
        return out

    def sampled(self, times, n):
        out = np.zeros((len(times), n))
        for d in self.terms:
            out = out + (d.sampled(times, n) if isinstance(d, Disturbance) else _per_time(d, times, n))
        return out

    def __repr__(self):
        return " + ".join(map(repr, self.terms)) if self.terms else "Sum()"


def matched(n, scale=1.0):
    """The default matched disturbance: a bounded step plus a sinusoid, on every joint.

    ``d_j(t) = scale · (0.3 N·m · 1[t >= 1 s] + 0.2 N·m · sin(2π · 1 Hz · t))``.  For the
    article's robots (Table I: ``m = 0.25 kg``, ``l = 1.2 m``) the gravity torques reach
    ``(m1 + m2) g l1 ≈ 5.9 N·m``, so this is a 5-10 % load change plus a 1 Hz ripple, with
    ``|d| <= 0.5 · scale`` N·m and ``|ḋ| <= 0.4π · scale ≈ 1.26 · scale`` N·m/s.

    Parameters
    ----------
    n : int
        Number of joints.
    scale : float, optional
        Factor on both amplitudes (default 1).

    Returns
    -------
    Sum
        ``Step(0.3 scale, t0=1) + Sine(0.2 scale, omega=2π)``.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n: expected a positive number of joints, got {n!r}")
    if not np.isfinite(scale):
        raise ValueError(f"scale: expected a finite factor, got {scale!r}")
    ones = np.ones(int(n))
    return (Step(MATCHED_STEP * scale * ones, t0=MATCHED_STEP_TIME)
            + Sine(MATCHED_SINE * scale * ones, omega=2 * np.pi * MATCHED_FREQUENCY))


def resolve(spec, n):
    """A disturbance from a name or a callable.

    Parameters
    ----------
    spec : None, "none", "matched" or callable
        ``None`` and ``"none"`` mean no disturbance; ``"matched"`` is :func:`matched(n)`.
    n : int
        Number of joints.

    Returns
    -------
    callable or None
    """
    if spec is None or (isinstance(spec, str) and spec == "none"):
        return None
    if isinstance(spec, str):
        if spec == "matched":
            return matched(n)
        raise ValueError(f"disturbance: expected 'none', 'matched' or a callable d(t, q, v), "
                         f"got {spec!r}")
    if not callable(spec):
        raise ValueError(f"disturbance: expected 'none', 'matched' or a callable d(t, q, v), "
                         f"got {spec!r}")
    return spec
