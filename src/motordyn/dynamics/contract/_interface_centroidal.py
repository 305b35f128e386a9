"""Public centre-of-mass and centroidal-momentum methods of :class:`~motordyn.Dynamics`.

Capability ``"centroidal"``: the total mass, the centre of mass, its velocity and Jacobian,
the centroidal momentum ``hg`` and its matrix ``Ag`` (``hg = Ag v``); capability
``"centroidal_rate"``: ``Ȧg``.  The sums run over the moving bodies: a link fixed to the
world carries no momentum and is left out, as in Pinocchio (whose universe inertia none of
its centre-of-mass functions counts).  ``hg`` is linear then angular, the angular momentum
taken about the centre of mass, in world axes (``pin.ccrba``).  Mixed into
:class:`~motordyn.dynamics.contract._interface.PublicInterface`.
"""

from __future__ import annotations

__all__ = ["CentroidalInterface"]


class CentroidalInterface:
    """The robot as one body: mass, centre of mass, centroidal momentum."""

    # ---------------------------------------------------------------- what a backend writes
    def _total_mass(self):
        """Σ m_j over the moving bodies, float."""
        self._need("centroidal", "the total mass")

    def _center_of_mass(self, q):
        """(B, 3)."""
        self._need("centroidal", "the centre of mass")

    def _com_velocity(self, q, v):
        """(B, 3)."""
        self._need("centroidal", "the centre-of-mass velocity")

    def _com_jacobian(self, q):
        """(B, 3, nv)."""
        self._need("centroidal", "the centre-of-mass Jacobian")

    def _centroidal_map(self, q):
        """``Ag``, (B, 6, nv), linear rows first."""
        self._need("centroidal", "the centroidal momentum matrix")

    def _centroidal_momentum(self, q, v):
        """``hg``, (B, 6), linear first."""
        self._need("centroidal", "the centroidal momentum")

    def _centroidal_map_rate(self, q, v):
        """``Ȧg``, (B, 6, nv)."""
        self._need("centroidal_rate", "the centroidal map's time derivative")

    def _with_mass(self, capability, term):
        """Refuse a term the backend does not provide, or that a massless robot leaves undefined."""
        if capability not in self.capabilities:
            self._need(capability, term)
        if not self.total_mass > 0:
            raise ValueError(f"{self.source}: the moving bodies have no mass (total mass "
                             f"{self.total_mass:g} kg): {term} is undefined")

    # ---------------------------------------------------------------- the public methods
    @property
    def total_mass(self):
        """The mass of the moving bodies, kg (``pin.computeTotalMass``).

        Links fixed to the world are left out; on a floating base that is nothing, and the
        total mass is the sum of every ``<mass>`` of the URDF.

        Returns
        -------
        float
        """
        if "centroidal" not in self.capabilities:
            self._need("centroidal", "the total mass")
        return float(self._total_mass())

    def center_of_mass(self, q):
        """The centre of mass ``c = Σ m_j c_j / m`` of the moving bodies, world frame (``pin.centerOfMass``).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
            One configuration, or a batch.

        Returns
        -------
        ndarray, shape (3,) or (B, 3), in m

        Raises
        ------
        ValueError
            The moving bodies have no mass.
        """
        self._with_mass("centroidal", "the centre of mass")
        return self._call(self._center_of_mass, q=q)

    def com_velocity(self, q, v):
        """The velocity ``ċ`` of the centre of mass, world frame (``data.vcom[0]``).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v : array_like, shape (nv,) or (B, nv)
            Joint velocities (a floating base's in its own frame).

        Returns
        -------
        ndarray, shape (3,) or (B, 3), in m/s
        """
        self._with_mass("centroidal", "the centre-of-mass velocity")
        return self._call(self._com_velocity, q=q, v=v)

    def com_jacobian(self, q):
        """The centre of mass's Jacobian, ``ċ = J_c v`` (``pin.jacobianCenterOfMass``).

        It is the linear rows of :meth:`centroidal_momentum_matrix` divided by the total mass.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)

        Returns
        -------
        ndarray, shape (3, nv) or (B, 3, nv)
            World axes, one column per velocity coordinate.
        """
        self._with_mass("centroidal", "the centre-of-mass Jacobian")
        return self._call(self._com_jacobian, q=q)

    def centroidal_momentum_matrix(self, q):
        """``Ag(q)``, with ``hg = Ag v`` (``pin.ccrba``): rows linear then angular momentum.

        The angular momentum is taken about the centre of mass, in world axes.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)

        Returns
        -------
        ndarray, shape (6, nv) or (B, 6, nv)
            Rows: linear momentum, then angular momentum about the centre of mass.
        """
        self._with_mass("centroidal", "the centroidal momentum matrix")
        return self._call(self._centroidal_map, q=q)

    def centroidal_momentum(self, q, v):
        """The centroidal momentum ``hg = [m ċ; k_c]``: linear, then angular about the centre of mass.

        Pinocchio's ``computeCentroidalMomentum`` (``data.hg``).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v : array_like, shape (nv,) or (B, nv)
            Joint velocities; ``hg`` is linear in them.

        Returns
        -------
        ndarray, shape (6,) or (B, 6), in kg·m/s and kg·m²/s
        """
        self._with_mass("centroidal", "the centroidal momentum")
        return self._call(self._centroidal_momentum, q=q, v=v)

    def centroidal_map_time_derivative(self, q, v):
        """``Ȧg = d/dt Ag(q(t))`` along the velocity ``v``, so that ``ḣg = Ag a + Ȧg v``.

        Pinocchio's ``dccrba`` and ``computeCentroidalMapTimeVariation`` (``data.dAg``).  In
        Pinocchio 4.1.0 the latter reads ``data.vcom[0]`` without computing it: on a fresh
        ``Data`` it leaves out the term ``Ag_lin × ċ`` of the angular rows (the centre of mass
        moves), which ``ḣg`` does not see (``ċ × m ċ = 0``); call ``pin.centerOfMass(model,
        data, q, v)`` before it, or ``pin.dccrba``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v : array_like, shape (nv,) or (B, nv)
            The velocity along which ``Ag`` changes.

        Returns
        -------
        ndarray, shape (6, nv) or (B, 6, nv)
            ``d/dt Ag(q(t))`` at ``q̇ = v``.
        """
        self._with_mass("centroidal_rate", "the centroidal map's time derivative")
        return self._call(self._centroidal_map_rate, q=q, v=v)
