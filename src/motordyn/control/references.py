"""Joint-space references ``t ↦ (q_d, q̇_d, q̈_d)`` for the controllers."""

from __future__ import annotations

import numpy as np

__all__ = ["Constant", "Sinusoid"]


class Constant:
    """A fixed target ``q_d`` (rad or m), with zero velocity and acceleration.

    Parameters
    ----------
    q : array_like, shape (n,) or (B, n)
    nv : int, optional
        The size of the zero velocity and acceleration, where it is not that of ``q``
        (ball, planar or floating joints: ``nv < nq``).  Default: ``q``'s.
    """

    def __init__(self, q, nv=None):
        self.q = np.asarray(q, dtype=float)
        self._zero = np.zeros_like(self.q) if nv is None else np.zeros(self.q.shape[:-1] + (int(nv),))

    def __call__(self, t):
        """Return ``(q_d, q̇_d, q̈_d)`` at time ``t`` (s)."""
        return self.q, self._zero, self._zero

    def final(self):
        """The target the error is measured against at the end of a run."""
        return self.q


class Sinusoid:
    """A smooth periodic reference ``q_d(t) = c + A ⊙ sin(ω t + φ)``, per joint.

    It starts at ``c + A sin φ`` with velocity ``A ω cos φ`` (at rest only where
    ``φ = ±π/2``): a smooth, non-constant trajectory whose velocity and acceleration are
    exact.

    Parameters
    ----------
    center, amplitude, omega, phase : array_like, shape (n,)
        Offset (rad), amplitude (rad), angular frequency (rad/s), phase (rad).
    """

    def __init__(self, center, amplitude, omega, phase):
        self.c, self.A, self.w, self.phi = (np.asarray(x, dtype=float)
                                            for x in (center, amplitude, omega, phase))

    def __call__(self, t):
        """Return ``(q_d, q̇_d, q̈_d)`` at time ``t`` (s)."""
        arg = self.w * t + self.phi
        return (self.c + self.A * np.sin(arg), self.A * self.w * np.cos(arg),
                -self.A * self.w**2 * np.sin(arg))

    def final(self):
        """Not a fixed target: the error is taken against ``q_d(t)`` along the run."""
        return None
