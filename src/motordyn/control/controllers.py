"""The article's controllers (Section 7) and the baselines, for n joints on any backend.

Each controller takes its *model* :class:`~motordyn.Dynamics` (which may differ from the
plant) and its gains.  The simulator samples it once per control period ``dt``:
``reset(t0, q, v, dt)`` then ``u = ctrl(t, q, v)`` on ``(B, nq)``, ``(B, nv)`` arrays;
``ctrl.signals`` holds its internals (sliding surfaces, integral states) for logging.  Errors
follow the article, ``θ̃ = q_d - q``, taken on the configuration manifold as
``q_d ⊖ q = model.difference(q, q_d)``; the deviations from the printed laws are in
``docs/paper-audit.md``.  These laws command every velocity coordinate: a robot with a
floating base (coordinates that take no torque) is refused with the reason.  A coupled mimic
joint has no coordinate and is driven through its leader.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Controller", "HamiltonianBangBang", "MomentumPD", "SlidingMode",
           "ComputedTorque", "IntegralSlidingMode", "PDGravity", "Passive", "LQR", "TVLQR"]


def _diag(x, n):
    """A gain given as a scalar, a vector or a matrix → (n, n) matrix."""
    x = np.asarray(x, dtype=float)
    return x if x.ndim == 2 else np.diag(np.broadcast_to(x, (n,)).astype(float))


class Controller:
    """Base class: holds the model and the reference, samples ``u`` by zero-order hold.

    Parameters
    ----------
    model : Dynamics
        The controller's model of the robot.
    reference : callable
        ``t ↦ (q_d, q̇_d, q̈_d)``, e.g. :class:`motordyn.control.references.Constant`.
    """

    #: whether the law needs every coordinate actuated (all of the article's laws do)
    fully_actuated = True
    #: whether the law reads configurations as vectors (the Bang-Bang split does)
    vector_space = False
    #: the law's compiled transcription, by name in :mod:`motordyn.control._laws_compiled` (numba
    #: is an optional extra, so the transcriptions sit in a module of their own), for
    #: ``simulate(..., compiled=True)``; ``None``: none, the Python loop runs it.  It is trusted
    #: only on the class that names it: an instance of a subclass runs the Python loop, unless
    #: the subclass names its law again.
    compiled_law = None

    def compiled_gains(self, B):
        """The gains :attr:`compiled_law` takes, beside the numpy law they mirror.

        Parameters
        ----------
        B : int
            The batch size (for a per-run feedforward torque).

        Returns
        -------
        dict
            Any of ``"mats"`` (up to five ``(n, n)`` matrices, in the compiled law's order),
            ``"vecs"`` (up to two ``(n,)`` vectors), ``"K"`` (``(n, 2n)``), ``"tau"``
            (``(B, n)``) and ``"flag"`` (bool).
        """
        return {}

    def __init__(self, model, reference):
        self.model, self.reference, self.n = model, reference, model.n
        self.signals = {}
        if self.fully_actuated and not model.actuated.all():
            raise ValueError(f"{type(self).__name__}: {model.source}: {int((~model.actuated).sum())} of "
                             f"{model.nv} velocity coordinates take no torque (a floating base), and this "
                             "law commands every coordinate; it cannot act on this robot")
        if self.vector_space and not model.cspace.euclidean:
            raise ValueError(f"{type(self).__name__}: {model.source}: its joint errors are configurations of "
                             "vector-space joints; ball, planar and floating joints are not")

    def reset(self, t0, q, v, dt):
        """Initialise the internal state for a batch and the control period.

        Parameters
        ----------
        t0 : float
            Start time (s).
        q, v : ndarray, shape (B, n)
            Measured initial state.
        dt : float
            Control period (s).
        """
        self.dt = dt

    def _errors(self, t, q, v):
        qd, vd, ad = self.reference(t)
        eq = qd - q if self.model.cspace.euclidean else self.model.difference(q, np.broadcast_to(qd, q.shape))
        return eq, vd - v, qd, vd, ad

    def __call__(self, t, q, v):
        """Torques ``u`` (N·m or N), shape (B, n), for the measured state at time ``t``."""
        raise NotImplementedError


class HamiltonianBangBang(Controller):
    """Hamiltonian Bang-Bang (Eqs. 71-72, 80-85, 113-116).

    With ``e = q - q_ref`` and the local Hamiltonians ``H_j(e, q̇)`` of the model (the
    telescoping split that gives Eqs. 78-79, evaluated at the error as in Eqs. 82-85),
    ``H_j1 = H_j - b_j e_j`` and ``H_j2 = H_j + b_j e_j``, and
    ``u_j = -u_max`` if ``H_j2 > H_j1`` else ``+u_max`` (Eq. 72).  The two Hamiltonians
    differ only in ``± b_j e_j``, so for ``b_j > 0`` the law is a relay on ``e_j``.

    Parameters
    ----------
    model, reference : see :class:`Controller`
    u_max : float or array_like, shape (n,)
        Torque of each switch (N·m).
    b : float or array_like, shape (n,)
        Weights ``b_j`` of Eqs. 80-85.
    """

    vector_space = True
    compiled_law = "bang_bang"

    def __init__(self, model, reference, u_max, b=1.0):
        super().__init__(model, reference)
        self.u_max = np.broadcast_to(np.asarray(u_max, dtype=float), (self.n,))
        self.b = np.broadcast_to(np.asarray(b, dtype=float), (self.n,))

    def __call__(self, t, q, v):
        e = q - self.reference(t)[0]
        H = self.model.telescoping_hamiltonians(e, v, frozen="inner")
        H1, H2 = H - self.b * e, H + self.b * e                              # Eqs. 82-85
        self.signals = {"H_max": np.maximum(H1, H2), "H_min": np.minimum(H1, H2)}
        return np.where(H2 > H1, -self.u_max, self.u_max)                    # Eq. 72

    def compiled_gains(self, B):
        return {"vecs": (self.u_max, self.b)}


class MomentumPD(Controller):
    """Decentralized PD on position and momentum errors (Eq. 90).

    ``τ = K_p θ̃ + K_v p̃ + ṗ_d + ∂H/∂q``, with ``p̃ = p_d - p``, ``p_d = M q̇_d`` and
    ``ṗ_d = M q̈_d + Ṁ q̇_d``.  The compensation ``∂H/∂q = Σ_j P_j·[L_i, s_i] - G_j·L_i``
    (Eqs. 88-89) is the article's, so the closed loop is ``p̃̇ = -K_p θ̃ - K_v p̃``; at the
    measured ``q̇`` it is ``g - Cᵀq̇``, so ``M``, ``C``, ``g`` and ``p`` come from one
    :meth:`~motordyn.Dynamics.terms` call (one kinematics pass, not four).

    Parameters
    ----------
    model, reference : see :class:`Controller`
    kp : float or array_like
        Position gain ``K_p`` (N·m/rad).
    kv : float or array_like
        Momentum gain ``K_v`` (1/s).
    """

    compiled_law = "momentum_pd"

    def __init__(self, model, reference, kp, kv):
        super().__init__(model, reference)
        self.kp, self.kv = _diag(kp, self.n), _diag(kv, self.n)

    def _momentum_terms(self, t, q, v):
        eq, _, _, vd, ad = self._errors(t, q, v)
        T = self.model.terms(q, v, ("M", "C", "g", "p"))          # one kinematics pass
        M, C, p = T["M"], T["C"], T["p"]
        pd = np.einsum("...ij,...j->...i", M, vd)
        pd_dot = np.einsum("...ij,...j->...i", M, ad) \
            + np.einsum("...ij,...j->...i", C + np.swapaxes(C, -1, -2), vd)
        dHdq = T["g"] - np.einsum("...ji,...j->...i", C, v)        # Eq. 88: ∂H/∂q = g - Cᵀq̇
        return eq, pd - p, pd_dot, dHdq

    def __call__(self, t, q, v):
        eq, ep, pd_dot, dHdq = self._momentum_terms(t, q, v)
        return eq @ self.kp.T + ep @ self.kv.T + pd_dot + dHdq               # Eq. 90

    def compiled_gains(self, B):
        return {"mats": (self.kp, self.kv)}


class SlidingMode(MomentumPD):
    """Decentralized sliding modes on momentum and position (Eq. 91).

    Surface ``S = θ̃ + p̃`` (Eq. 91's ``S_i = -L_i·Σ_j N_j s_j + θ̃_i`` for ``p_d = 0``);
    ``τ = K sign(S) + K_S S + θ̃̇ + ṗ_d + ∂H/∂q`` gives ``Ṡ = -K sign(S) - K_S S``.
    (The article prints ``θ̃`` where ``θ̃̇`` is needed; ``docs/paper-audit.md``.)  On
    ``S = 0``, ``M (q̇ - q̇_d) = θ̃``, so the error decays.

    Parameters
    ----------
    model, reference : see :class:`Controller`
    k : float or array_like
        Switching gain ``K`` (N·m).
    ks : float or array_like
        Linear gain ``K_S`` (1/s).
    printed : bool, optional
        Use Eq. 91's printed ``+θ̃`` instead of ``+θ̃̇`` (default False); then
        ``Ṡ = -K sign(S) - K_S S + θ̃̇ - θ̃``.  For the audit (``docs/paper-audit.md``).
    """

    compiled_law = "sliding_mode"

    def __init__(self, model, reference, k, ks, printed=False):
        Controller.__init__(self, model, reference)
        self.k, self.ks, self.printed = _diag(k, self.n), _diag(ks, self.n), bool(printed)

    def __call__(self, t, q, v):
        eq, ep, pd_dot, dHdq = self._momentum_terms(t, q, v)
        ev = eq if self.printed else self._errors(t, q, v)[1]
        S = eq + ep
        self.signals = {"S": S}
        return np.sign(S) @ self.k.T + S @ self.ks.T + ev + pd_dot + dHdq    # Eq. 91

    def compiled_gains(self, B):
        return {"mats": (self.k, self.ks), "flag": self.printed}


class ComputedTorque(Controller):
    """Computed torque ``u0 = M a_d + C q̇ + g`` (Eqs. 124, 126, 129), one inverse-dynamics call.

    ``a_d = q̈_d + K_p e1 + K_d e2`` with ``e1 = q_d - q``, ``e2 = q̇_d - q̇``, so the
    nominal error obeys ``ë1 = -K_p e1 - K_d e2`` (the article prints ``-K_p e1 - K_d e2``
    in ``a_d``, Eq. 126, which makes Eq. 128 unstable; ``docs/paper-audit.md``).

    Parameters
    ----------
    model, reference : see :class:`Controller`
    kp : float or array_like
        ``K_p = diag(ω_i²)`` (1/s²).
    kd : float or array_like
        ``K_d = diag(2 ω_i)`` (1/s).
    """

    compiled_law = "computed_torque"

    def __init__(self, model, reference, kp, kd):
        super().__init__(model, reference)
        self.kp, self.kd = _diag(kp, self.n), _diag(kd, self.n)

    def _u0(self, t, q, v):
        """``u0``, ``e1``, ``e2`` and the feedback ``K_p e1 + K_d e2``."""
        e1, e2, _, _, ad = self._errors(t, q, v)
        fb = e1 @ self.kp.T + e2 @ self.kd.T
        return self.model.inverse_dynamics(q, v, ad + fb), e1, e2, fb        # Eq. 126 (corrected)

    def __call__(self, t, q, v):
        return self._u0(t, q, v)[0]                                          # Eq. 124

    def compiled_gains(self, B):
        return {"mats": (self.kp, self.kd)}


class IntegralSlidingMode(ComputedTorque):
    """Computed torque with integral sliding modes and super-twisting (Eqs. 123-136).

    ``u = u0 + u1`` (Eq. 123).  Surface ``s = Λ e1 + e2 + z`` (Eq. 130) with
    ``ż = -Λ e2 - q̈_d + f + B u0 = -Λ e2 + K_p e1 + K_d e2`` and ``z(0) = -Λ e1(0) - e2(0)``
    (Eq. 132, sign of ``Λ e2`` corrected), so ``ṡ = -B (u1 + d)`` for a matched
    disturbance ``d`` (Eq. 133).  Super-twisting (Eq. 134):
    ``u1 = α1 |s|^½ sign(s) + w``, ``ẇ = α2 sign(s)``.  ``z`` and ``w`` are integrated
    by explicit Euler at the control period.

    Parameters
    ----------
    model, reference, kp, kd : see :class:`ComputedTorque`
    alpha1, alpha2 : float or array_like
        Super-twisting gains (N·m/√(rad/s), N·m/s).
    lam : float or array_like
        Surface gain ``Λ`` (the article's ``C``, 1/s).
    """

    compiled_law = "ismc"

    def __init__(self, model, reference, kp, kd, alpha1, alpha2, lam=1.0):
        super().__init__(model, reference, kp, kd)
        self.a1, self.a2, self.lam = _diag(alpha1, self.n), _diag(alpha2, self.n), _diag(lam, self.n)

    def reset(self, t0, q, v, dt):
        super().reset(t0, q, v, dt)
        e1, e2 = self._errors(t0, q, v)[:2]
        self.z = -(e1 @ self.lam.T) - e2                                     # Eq. 132: s(0) = 0
        self.w = np.zeros_like(self.z)

    def __call__(self, t, q, v):
        u0, e1, e2, fb = self._u0(t, q, v)
        s = e1 @ self.lam.T + e2 + self.z                                    # Eq. 130
        sg = np.sign(s)
        u1 = (np.sqrt(np.abs(s)) * sg) @ self.a1.T + self.w                  # Eq. 134
        self.signals = {"s": s, "z": self.z, "u1": u1}
        self.z = self.z + self.dt * (fb - e2 @ self.lam.T)                   # Eq. 132 (corrected)
        self.w = self.w + self.dt * (sg @ self.a2.T)
        return u0 + u1

    def compiled_gains(self, B):
        return {"mats": (self.kp, self.kd, self.a1, self.a2, self.lam)}


class PDGravity(Controller):
    """PD with gravity compensation: ``τ = K_p e1 + K_d e2 + g(q)``.

    Parameters
    ----------
    model, reference : see :class:`Controller`
    kp, kd : float or array_like
        Gains (N·m/rad, N·m·s/rad).
    """

    compiled_law = "pd_gravity"

    def __init__(self, model, reference, kp, kd):
        super().__init__(model, reference)
        self.kp, self.kd = _diag(kp, self.n), _diag(kd, self.n)

    def __call__(self, t, q, v):
        e1, e2 = self._errors(t, q, v)[:2]
        return e1 @ self.kp.T + e2 @ self.kd.T + self.model.gravity(q)

    def compiled_gains(self, B):
        return {"mats": (self.kp, self.kd)}


class Passive(Controller):
    """No torque at all: ``u = 0`` (the robot moves freely under gravity).

    Parameters
    ----------
    model : Dynamics
    reference : callable, optional
        Recorded only (default: the model's neutral configuration at rest).
    """

    fully_actuated = False

    def __init__(self, model, reference=None):
        if reference is None:
            q0, z = model.neutral(), np.zeros(model.nv)
            reference = lambda t: (q0, z, z)  # noqa: E731
        super().__init__(model, reference)

    def __call__(self, t, q, v):
        return np.zeros((len(q), self.n))


class LQR(Controller):
    """LQR on the exact linearization at the reference's state at ``t = 0``, through the model.

    ``ẋ = A x + B δu`` with ``x = (q ⊖ q_d, q̇ - q̇_d)`` and ``A, B`` from
    :meth:`~motordyn.Dynamics.linearize` at ``(q_d(0), q̇_d(0), τ_d(0))``, ``τ_d`` the
    inverse dynamics of the reference; ``K`` from python-control's ``lqr``;
    ``u = τ_d(t) - K x``.  For a constant reference ``τ_d = g(q_r)``.

    Parameters
    ----------
    model, reference : see :class:`Controller`
        ``reference(0)`` must be one state of shape (n,); it may move (nonzero velocity).
    Q, R : array_like, optional
        State and input weights (default ``diag(100, ..., 1, ...)`` and ``1``).
    """

    vector_space = True
    compiled_law = "lqr"

    def __init__(self, model, reference, Q=None, R=None):
        import control

        super().__init__(model, reference)
        qr, vr, ar = (np.asarray(x, dtype=float) for x in reference(0.0))
        if qr.ndim != 1:
            raise ValueError("LQR: reference must be one state of shape (n,)")
        self.Q, self.R = _weights(self.n, Q, R)
        tau = model.inverse_dynamics(qr, vr, ar)
        sys = model.linearize(qr, vr, tau)
        self.K = np.asarray(control.lqr(sys.A, sys.B, self.Q, self.R)[0])
        self.qr, self.u_ref = qr, tau

    def _state_error(self, t, q, v):
        e1, e2, qd, vd, ad = self._errors(t, q, v)
        return np.concatenate([-e1, -e2], axis=-1), self.model.inverse_dynamics(
            np.broadcast_to(qd, q.shape), np.broadcast_to(vd, v.shape), np.broadcast_to(ad, v.shape))

    def __call__(self, t, q, v):
        x, tau = self._state_error(t, q, v)
        return tau - x @ self.K.T

    def compiled_gains(self, B):
        qd, vd, ad = self.reference(0.0)                          # a constant target: τ_d once
        n = self.n
        tau = self.model.inverse_dynamics(np.broadcast_to(qd, (B, n)), np.broadcast_to(vd, (B, n)),
                                          np.broadcast_to(ad, (B, n)))
        return {"K": self.K, "tau": tau}


class TVLQR(LQR):
    """Time-varying LQR along the reference: discrete Riccati recursion on the exact linearizations.

    At ``reset`` the reference is sampled on the control grid ``t0 + k dt`` over ``horizon``;
    each sample is linearized exactly (:meth:`~motordyn.Dynamics.linearization_matrices`,
    one batch), discretized by zero-order hold (``expm``), and the gains ``K_k`` come from the
    backward recursion ``P_k = Q dt + A_kᵀ P_{k+1} (A_k - B_k K_k)`` with
    ``K_k = (R dt + B_kᵀ P_{k+1} B_k)⁻¹ B_kᵀ P_{k+1} A_k``, ``P_N = Q dt``.  Then
    ``u = τ_d(t) - K_k x`` as :class:`LQR` (the last gain is held after the horizon).

    Parameters
    ----------
    model, reference : see :class:`Controller`
    horizon : float
        Length of the gain schedule (s).
    Q, R : array_like, optional
        As :class:`LQR`.
    """

    compiled_law = None                # its gain moves with the reference

    def __init__(self, model, reference, horizon, Q=None, R=None):
        Controller.__init__(self, model, reference)
        if not (np.isfinite(horizon) and horizon > 0):
            raise ValueError(f"horizon: expected a positive duration (s), got {horizon}")
        self.horizon = float(horizon)
        self.Q, self.R = _weights(self.n, Q, R)

    def reset(self, t0, q, v, dt):
        super().reset(t0, q, v, dt)
        n, N = self.n, int(np.ceil(self.horizon / dt))
        t = t0 + dt * np.arange(N)
        qd, vd, ad = (np.asarray(x, dtype=float) for x in self.reference(t[:, None]))
        qd, vd, ad = (np.broadcast_to(x, (N, n)) for x in (qd, vd, ad))
        A, B = self.model.linearization_matrices(qd, vd, self.model.inverse_dynamics(qd, vd, ad))
        Z = np.zeros((N, 3 * n, 3 * n))
        Z[:, :2 * n, :2 * n], Z[:, :2 * n, 2 * n:] = A * dt, B * dt
        E = _expm(Z)                                           # ZOH: [[A_d, B_d], [0, I]]
        Ad, Bd = E[:, :2 * n, :2 * n], E[:, :2 * n, 2 * n:]
        Qd, Rd = self.Q * dt, self.R * dt
        P, K = Qd.copy(), np.empty((N, n, 2 * n))
        for k in range(N - 1, -1, -1):
            BtP = Bd[k].T @ P
            K[k] = np.linalg.solve(Rd + BtP @ Bd[k], BtP @ Ad[k])
            P = Qd + Ad[k].T @ P @ (Ad[k] - Bd[k] @ K[k])
            P = 0.5 * (P + P.T)
        self.gains, self.t0 = K, t0

    def __call__(self, t, q, v):
        k = min(int(round((t - self.t0) / self.dt)), len(self.gains) - 1)
        x, tau = self._state_error(t, q, v)
        return tau - x @ self.gains[k].T


def _expm(Z):
    """``exp(Z)`` for a batch: the Taylor series to order 12 where ``|Z|₁ ≤ 0.1`` (error below 1e-23),
    else :func:`scipy.linalg.expm`."""
    if np.abs(Z).sum(-2).max(initial=0.0) > 0.1:
        from scipy.linalg import expm
        return expm(Z)
    E = term = np.broadcast_to(np.eye(Z.shape[-1]), Z.shape).copy()
    for k in range(1, 13):
        term = term @ Z / k
        E = E + term
    return E


def _weights(n, Q, R):
    """Default LQR weights ``diag(100, ..., 1, ...)`` and ``I``."""
    Q = np.diag(np.r_[np.full(n, 100.0), np.ones(n)]) if Q is None else np.asarray(Q, dtype=float)
    R = np.eye(n) if R is None else np.asarray(R, dtype=float)
    return Q, R
