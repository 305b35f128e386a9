"""The one ``Dynamics`` interface that both backends implement.

Every public method takes one state ``(n,)`` or a batch ``(B, n)`` (arguments of the two
shapes broadcast against each other) and returns results with the matching leading axis.
A backend implements the private ``_name`` methods on ``(B, n)`` arrays; the terms that
follow from others by identity (bias, forward dynamics by Cholesky, velocities,
Hamiltonian and its gradient, the telescoping Hamiltonians) are written once here.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Dynamics", "SingularMassMatrixError"]

#: forward_dynamics / velocities refuse a mass matrix whose estimated condition number is larger
MAX_CONDITION = 1e12


class SingularMassMatrixError(np.linalg.LinAlgError, ValueError):
    """The mass matrix is singular or too ill-conditioned to solve at a configuration."""


def all_finite(*xs):
    """Whether every entry of the arrays is finite: one sum each on the common path.

    Parameters
    ----------
    *xs : ndarray

    Returns
    -------
    bool
    """
    total = 0.0
    for x in xs:
        total += x.sum()
    return math.isfinite(total) or all(np.isfinite(x).all() for x in xs)


def _positive_definite(M):
    try:
        np.linalg.cholesky(M)
        return True
    except np.linalg.LinAlgError:
        return False


class Dynamics:
    """Rigid-body dynamics of a fixed-base robot (article Sections 4-6).


    Parameters
    ----------
    joint_names : sequence of str
    source : str
        The URDF the robot was read from (named in error messages).

    Attributes
    ----------
    n : int
        Number of joints (``nq = nv = n``; continuous joints are plain angles).
    joint_names : tuple of str
        Joint order of every vector: depth-first from the root, children in URDF order.
    n_bodies : int
        Number of moving bodies (one per joint).
    backend : str
        ``"ga"`` or ``"pinocchio"``.
    """

    backend = ""

    def __init__(self, joint_names, source=""):
        self.joint_names = tuple(joint_names)
        self.n = len(self.joint_names)
        self.n_bodies = self.n
        self.source = str(source)

    def __repr__(self):
        return f"<{type(self).__name__} {self.source!r}: n={self.n}>"

    def with_mass_scale(self, scale):
        """The same robot with every body's mass and inertia multiplied by ``scale``.


        Parameters
        ----------
        scale : float
            Positive factor (for a plant/model parametric mismatch).

        Returns
        -------
        Dynamics
        """
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale: expected a positive finite factor, got {scale}")
        return self._scaled(float(scale))

    # ---------------------------------------------------------------- input handling
    def _inputs(self, **arrays):
        """Validate arguments: each (n,) or (B, n), finite.

        Returns C-contiguous float arrays of shape (B, n) (one state: B = 1) and the batch
        size, ``None`` when every argument was a single state.
        """
        out, lead = [np.asarray(x, dtype=float) for x in arrays.values()], None
        for name, x in zip(arrays, out):
            if x.ndim not in (1, 2) or x.shape[-1] != self.n:
                raise ValueError(f"{name}: expected shape ({self.n},) or (B, {self.n}), got {x.shape}")
            if x.ndim == 2:
                if lead is not None and lead != x.shape[0]:
                    raise ValueError(f"{name}: batch size {x.shape[0]} does not match {lead}")
                lead = x.shape[0]
        if not all_finite(*out):                 # one check for all; then name the argument
            name, x = next((nm, x) for nm, x in zip(arrays, out) if not np.all(np.isfinite(x)))
            bad = np.argwhere(~np.isfinite(x))[0]
            raise ValueError(f"{name}: contains NaN or inf (at index {tuple(int(i) for i in bad)})")
        if lead is None:
            return [x[None] for x in out], None
        return [np.ascontiguousarray(x) if x.ndim == 2 else np.tile(x, (lead, 1)) for x in out], lead

    @staticmethod
    def _out(x, lead):
        return x[0] if lead is None else x

    def _call(self, impl, **arrays):
        xs, lead = self._inputs(**arrays)
        res = impl(*xs)
        if isinstance(res, tuple):
            return tuple(self._out(r, lead) for r in res)
        return self._out(res, lead)

    # ---------------------------------------------------------------- public interface
    def inverse_dynamics(self, q, v, a):
        """Joint torques ``τ = M(q) a + C(q, v) v + g(q)`` (Eqs. 51, 55).


        Parameters
        ----------
        q, v, a : array_like, shape (n,) or (B, n)

        Returns
        -------
        ndarray, shape (n,) or (B, n)
        """
        return self._call(self._rnea, q=q, v=v, a=a)

    def mass_matrix(self, q):
        """Joint-space inertia matrix ``M(q)`` (Eqs. 40, 96-97), shape (..., n, n).

        Parameters
        ----------
        q : array_like, shape (n,) or (B, n)
            Joint positions (rad or m).

        Returns
        -------
        ndarray, shape (n, n) or (B, n, n)
        """
        return self._call(self._mass, q=q)

    def coriolis_matrix(self, q, v):
        """Christoffel-consistent Coriolis matrix ``C(q, v)``, ``Ṁ = C + Cᵀ``, shape (..., n, n).

        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)
            Joint positions and velocities.

        Returns
        -------
        ndarray, shape (n, n) or (B, n, n)
        """
        return self._call(self._coriolis, q=q, v=v)

    def gravity(self, q):
        """Generalized gravity ``g(q) = ∂V/∂q`` (Eqs. 52-54), shape (..., n).

        Parameters
        ----------
        q : array_like, shape (n,) or (B, n)
            Joint positions.

        Returns
        -------
        ndarray, shape (n,) or (B, n)
        """
        return self._call(self._gravity, q=q)

    def bias(self, q, v):
        """Nonlinear effects ``C(q, v) v + g(q)`` (inverse dynamics at zero acceleration).

        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)
            Joint positions and velocities.

        Returns
        -------
        ndarray, shape (n,) or (B, n)
        """
        return self._call(lambda q, v: self._rnea(q, v, np.zeros_like(q)), q=q, v=v)

    def forward_dynamics(self, q, v, tau):
        """Joint accelerations ``M⁻¹ (τ - C v - g)``, by a Cholesky solve (Eq. 120).


        Parameters
        ----------
        q, v, tau : array_like, shape (n,) or (B, n)
            Joint positions, velocities and torques.

        Returns
        -------
        ndarray, shape (n,) or (B, n)

        Raises
        ------
        SingularMassMatrixError
            If ``M(q)`` is singular or ill-conditioned at one of the configurations.
        """
        return self._call(self._forward, q=q, v=v, tau=tau)

    def momenta(self, q, v):
        """Generalized momenta ``p = M(q) v = ∂L/∂q̇`` (Eqs. 26, 40, 57), shape (..., n).

        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)
            Joint positions and velocities.

        Returns
        -------
        ndarray, shape (n,) or (B, n)
        """
        return self._call(self._momenta, q=q, v=v)

    def velocities(self, q, p):
        """Joint velocities ``q̇ = M(q)⁻¹ p`` (Eq. 41), by a Cholesky solve.

        Parameters
        ----------
        q, p : array_like, shape (n,) or (B, n)
            Joint positions and generalized momenta.

        Returns
        -------
        ndarray, shape (n,) or (B, n)
        """
        return self._call(self._mass_solve, q=q, p=p)

    def body_twists(self, q, v):
        """World-frame twists ``s_j`` of the bodies (Eq. 47), angular-first, shape (..., n_bodies, 6).

        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)
            Joint positions and velocities.

        Returns
        -------
        ndarray, shape (n_bodies, 6) or (B, n_bodies, 6)
        """
        return self._call(self._twists, q=q, v=v)

    def body_momenta(self, q, v):
        """World-frame body momenta ``P_j = N_j(s_j)`` (Eq. 49), angular-first, (..., n_bodies, 6).

        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)
            Joint positions and velocities.

        Returns
        -------
        ndarray, shape (n_bodies, 6) or (B, n_bodies, 6)
        """
        return self._call(self._body_momenta, q=q, v=v)

    def frame_placements(self, q):
        """World placements of the body (joint) frames as 4x4 matrices, (..., n_bodies, 4, 4).

        Parameters
        ----------
        q : array_like, shape (n,) or (B, n)
            Joint positions.

        Returns
        -------
        ndarray, shape (n_bodies, 4, 4) or (B, n_bodies, 4, 4)
        """
        return self._call(self._placements, q=q)

    def kinetic_energy(self, q, v):
        """Kinetic energy ``T = ½ Σ_j P_j · s_j`` (Eq. 12), shape (...).

        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)
            Joint positions and velocities.

        Returns
        -------
        ndarray, shape () or (B,), in J
        """
        return self._call(lambda q, v: self._body_energies(q, v)[0].sum(-1), q=q, v=v)

    def potential_energy(self, q):
        """Potential energy ``V = -Σ_j m_j g · c_j`` (Pinocchio's zero), shape (...).

        Parameters
        ----------
        q : array_like, shape (n,) or (B, n)
            Joint positions.

        Returns
        -------
        ndarray, shape () or (B,), in J
        """
        return self._call(lambda q: self._body_energies(q, np.zeros_like(q))[1].sum(-1), q=q)

    def hamiltonian(self, q, p):
        """Total Hamiltonian ``H(q, p) = ½ pᵀ M⁻¹ p + V(q)`` (Eqs. 38, 43, 86), shape (...).

        Parameters
        ----------
        q, p : array_like, shape (n,) or (B, n)
            Joint positions and generalized momenta.

        Returns
        -------
        ndarray, shape () or (B,), in J
        """
        def impl(q, p):
            v = self._mass_solve(q, p)
            return 0.5 * np.einsum("bi,bi->b", p, v) + self._body_energies(q, v)[1].sum(-1)
        return self._call(impl, q=q, p=p)

    def hamiltonian_gradient(self, q, p):
        """Gradient of ``H(q, p)``: ``(∂H/∂q, ∂H/∂p) = (g - Cᵀ q̇, q̇)`` (Eqs. 28-36, 41, 88).


        Parameters
        ----------
        q, p : array_like, shape (n,) or (B, n)
            Joint positions and generalized momenta.

        Returns
        -------
        dH_dq, dH_dp : ndarray, shape (n,) or (B, n)
        """
        return self._call(self._hamiltonian_gradient, q=q, p=p)

    def momentum_rate(self, q, p, tau):
        """Hamilton's second equation ``ṗ = τ - ∂H/∂q`` (Eqs. 34, 63, 89).

        Parameters
        ----------
        q, p, tau : array_like, shape (n,) or (B, n)
            Joint positions, generalized momenta and joint torques.

        Returns
        -------
        ndarray, shape (n,) or (B, n)
        """
        return self._call(lambda q, p, tau: tau - self._hamiltonian_gradient(q, p)[0],
                          q=q, p=p, tau=tau)

    def local_hamiltonians(self, q, v):
        """Per-body Hamiltonians ``H_j = P_j · s_j - L_j = T_j + V_j`` (Eqs. 56-59, 73).

        ``L_j = ½ P_j · s_j - V_j`` is body ``j``'s Lagrangian, so ``H_j`` is its own energy
        and ``Σ_j H_j = H`` (Eq. 70).  Shape (..., n).

        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)
            Joint positions and velocities.

        Returns
        -------
        ndarray, shape (n,) or (B, n), in J
        """
        return self._call(lambda q, v: sum(self._body_energies(q, v)), q=q, v=v)

    def telescoping_hamiltonians(self, q, v, frozen="outer"):
        """Per-joint telescoping split of ``H`` (Eqs. 66-69), with ``H_j(0) = 0`` (Eqs. 78-79).

        Let ``H_S(q, v)`` be the energy with every joint outside ``S`` held at ``q = v = 0``.
        With ``frozen="outer"`` (Eq. 66 as printed) ``H_k = H_{1..k} - H_{1..k-1}``; with
        ``frozen="inner"`` ``H_k = H_{k..n} - H_{k+1..n}``, the assignment of the article's
        2-DOF expressions (Eqs. 76-79; see ``docs/dynamics.md``).  Either way
        ``Σ_k H_k = H - H(0, 0)`` and ``H_k(0, 0) = 0``.


        Parameters
        ----------
        q, v : array_like, shape (n,) or (B, n)
        frozen : {"outer", "inner"}

        Returns
        -------
        ndarray, shape (n,) or (B, n)
        """
        if frozen not in ("outer", "inner"):
            raise ValueError(f"frozen: expected 'outer' or 'inner', got {frozen!r}")
        n = self.n
        keep = np.tri(n + 1, n, -1, dtype=bool)          # row k keeps joints < k
        if frozen == "inner":
            keep = ~keep[::-1]                            # row k keeps joints >= n - k

        def impl(q, v):
            B = q.shape[0]
            qs = (q[:, None, :] * keep).reshape(-1, n)   # all n + 1 masked states, one batch
            vs = (v[:, None, :] * keep).reshape(-1, n)
            T, V = self._body_energies(qs, vs)
            E = (T + V).sum(-1).reshape(B, n + 1)
            E = E - E[:, :1]                             # H_∅ = H(0, 0)
            d = np.diff(E, axis=1)
            return d if frozen == "outer" else d[:, ::-1]
        return self._call(impl, q=q, v=v)

    # ---------------------------------------------------------------- derived implementations
    def _solve(self, q, M, b):
        """Solve ``M x = b`` by Cholesky, refusing singular or ill-conditioned ``M``."""
        try:
            L = np.linalg.cholesky(M)
            d = np.diagonal(L, axis1=-2, axis2=-1)
            bad = (d.min(-1) <= 0) | ((d.max(-1) / d.min(-1)) ** 2 > MAX_CONDITION)
        except np.linalg.LinAlgError:       # error path only: find the states that failed
            bad = np.array([not _positive_definite(m) for m in M])
        self._refuse(q, bad)
        y = np.linalg.solve(L, b[..., None])
        return np.linalg.solve(np.swapaxes(L, -1, -2), y)[..., 0]

    def _mass_solve(self, q, b):
        """``M(q)⁻¹ b`` by Cholesky, refusing singular or ill-conditioned ``M``."""
        return self._solve(q, self._mass(q), b)

    def _refuse(self, q, bad):
        """Raise :class:`SingularMassMatrixError` naming the first configuration flagged ``bad``."""
        if np.any(bad):
            k = int(np.argmax(bad))
            raise SingularMassMatrixError(
                f"{self.source}: mass matrix singular or ill-conditioned (condition > "
                f"{MAX_CONDITION:.0e}) at configuration q = {np.array2string(q[k], precision=6)}"
                + (f" (batch index {k})" if len(q) > 1 else ""))

    def _forward(self, q, v, tau):
        return self._mass_solve(q, tau - self._rnea(q, v, np.zeros_like(q)))

    def _momenta(self, q, v):
        return np.einsum("bij,bj->bi", self._mass(q), v)

    def _hamiltonian_gradient(self, q, p):
        v = self._mass_solve(q, p)
        return self._gravity(q) - np.einsum("bji,bj->bi", self._coriolis(q, v), v), v
