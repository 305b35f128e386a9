"""Public frame methods of :class:`~motordyn.Dynamics` (capability ``"frames"``).

Every URDF link is a named frame (:mod:`motordyn.model.frames`); a frame is given by its name
or by its index in ``dyn.frame_names``.  The Jacobians, velocities and accelerations are in
Pinocchio's row order, linear then angular, in the references of
:mod:`motordyn.dynamics.contract.frames`.  Mixed into :class:`~motordyn.dynamics.contract._interface.PublicInterface`;
a backend implements the private terms below (``docs/backends.md``).
"""

from __future__ import annotations

from motordyn.dynamics.contract.frames import classical_flag, reference_name
from motordyn.model.frames import frame_index

__all__ = ["FrameInterface"]


class FrameInterface:
    """Named frames: placements, Jacobians and their rates, velocities and accelerations."""

    # ---------------------------------------------------------------- what a backend writes
    # (on validated batches: q (B, nq), v and a (B, nv); k a frame index; reference checked)
    def _frame_placements(self, q):
        """World placements of every frame, (B, n_frames, 4, 4)."""
        self._need("frames", "frame placements")

    def _frame_placement(self, q, k):
        """World placement of frame ``k``, (B, 4, 4) (default: from :meth:`_frame_placements`)."""
        return self._frame_placements(q)[:, k]

    def _frame_jacobian(self, q, k, reference):
        """Frame ``k``'s Jacobian, linear rows first, (B, 6, nv)."""
        self._need("frames", "frame Jacobians")

    def _frame_velocity(self, q, v, k, reference):
        """Frame ``k``'s velocity, linear first, (B, 6)."""
        self._need("frames", "frame velocities")

    def _frame_acceleration(self, q, v, a, k, reference, classical):
        """Frame ``k``'s spatial (or classical) acceleration, linear first, (B, 6)."""
        self._need("frames", "frame accelerations")

    def _frame_jacobian_dot(self, q, v, k, reference):
        """The time derivative of frame ``k``'s Jacobian along ``v``, (B, 6, nv)."""
        self._need("frames", "frame Jacobians' time derivatives")

    # ---------------------------------------------------------------- the public methods
    @property
    def frame_names(self):
        """Names of the frames: every URDF link, fixed-joint children included.

        The bodies' own links come first, in body order (frame ``k < n_bodies`` is the child
        link of the moving joint ``body_names[k]``), then the other links in the URDF's
        depth-first order; a robot built in code lists its bodies.

        Returns
        -------
        tuple of str

        Raises
        ------
        NotProvidedError
            The backend does not declare the capability ``"frames"``.
        """
        if "frames" not in self.capabilities:
            self._need("frames", "named frames")
        return self._frame_names

    def frame_index(self, frame):
        """The index in :attr:`frame_names` of ``frame`` (a name, or an index, checked).

        :func:`motordyn.model.frames.frame_index` on this robot's names: an unknown name raises
        ``ValueError`` with the nearest names suggested, as does an index out of range.

        Parameters
        ----------
        frame : str or int

        Returns
        -------
        int
        """
        return frame_index(self.frame_names, frame, self.source)

    def _frame_reference(self, frame, reference):
        """``frame`` as an index and ``reference`` checked (:mod:`motordyn.dynamics.contract.frames`)."""
        return self.frame_index(frame), reference_name(reference)

    def frame_placement(self, q, frame):
        """The world placement of a frame, 4x4 ``[[R, p], [0, 1]]``: Pinocchio's ``data.oMf``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
            One configuration, or a batch.
        frame : str or int
            A name of :attr:`frame_names`, or its index.
            A name of :attr:`frame_names`, or its index.

        Returns
        -------
        ndarray, shape (4, 4) or (B, 4, 4)
            World from frame: the frame's axes in the world, and its origin.
        """
        k = self.frame_index(frame)
        return self._call(lambda q: self._frame_placement(q, k), q=q)

    def frame_placements(self, q):
        """The world placements of every frame, in the order of :attr:`frame_names`.

        The first ``n_bodies`` are the bodies' frames (:meth:`body_placements`).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)

        Returns
        -------
        ndarray, shape (n_frames, 4, 4) or (B, n_frames, 4, 4)
            One placement per frame, in the order of :attr:`frame_names`.
        """
        if "frames" not in self.capabilities:
            self._need("frames", "frame placements")
        return self._call(self._frame_placements, q=q)

    def frame_jacobian(self, q, frame, reference="local_world_aligned"):
        """A frame's geometric Jacobian ``J(q)``, rows linear then angular: its velocity is ``J v``.

        In ``"world"`` its columns are the screw lines of the joints that move the frame's
        body (zero elsewhere), halves swapped; ``"local_world_aligned"`` takes them to the
        frame's origin, ``"local"`` also into its axes (:mod:`motordyn.dynamics.contract.frames`).
        Pinocchio's ``getFrameJacobian`` (whose default reference is ``LOCAL``).  Mimic joints
        are reduced by the coupling.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        frame : str or int
        reference : {"local_world_aligned", "world", "local"}
            Where and in which axes the Jacobian's rows are taken.

        Returns
        -------
        ndarray, shape (6, nv) or (B, 6, nv)
            Rows ``[v; ω]``, one column per velocity coordinate.
        """
        k, ref = self._frame_reference(frame, reference)
        return self._call(lambda q: self._frame_jacobian(q, k, ref), q=q)

    def frame_velocity(self, q, v, frame, reference="local_world_aligned"):
        """A frame's velocity ``J(q) v``, linear then angular: Pinocchio's ``getFrameVelocity``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v : array_like, shape (nv,) or (B, nv)
            Joint velocities (a floating base's in its own frame).
        frame : str or int
        reference : {"local_world_aligned", "world", "local"}
            Where and in which axes the velocity is expressed.

        Returns
        -------
        ndarray, shape (6,) or (B, 6)
            ``[ṗ; ω]`` in ``"local_world_aligned"`` (m/s, rad/s).
        """
        k, ref = self._frame_reference(frame, reference)
        return self._call(lambda q, v: self._frame_velocity(q, v, k, ref), q=q, v=v)

    def frame_acceleration(self, q, v, a, frame, reference="local_world_aligned", classical=False):
        """A frame's acceleration at ``(q, v, a)``, linear then angular, gravity left out.

        Spatial (``classical=False``), as Pinocchio's ``getFrameAcceleration``: the rate of the
        twist in ``"world"`` and ``"local"``, the local one turned into world axes in
        ``"local_world_aligned"``.  Classical (``classical=True``, ``getFrameClassicalAcceleration``):
        the linear part plus ``ω × v``, the acceleration ``p̈`` of the frame's origin in
        ``"local_world_aligned"`` (and ``Rᵀ p̈`` in ``"local"``).

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v, a : array_like, shape (nv,) or (B, nv)
        frame : str or int
        reference : {"local_world_aligned", "world", "local"}
            Where and in which axes the acceleration is expressed.
        classical : bool
            Add ``ω × v`` to the linear part (the acceleration of the frame's origin).

        Returns
        -------
        ndarray, shape (6,) or (B, 6)
            Linear (m/s²), then angular (rad/s²).
        """
        (k, ref), cl = self._frame_reference(frame, reference), classical_flag(classical)
        return self._call(lambda q, v, a: self._frame_acceleration(q, v, a, k, ref, cl), q=q, v=v, a=a)

    def frame_jacobian_time_derivative(self, q, v, frame, reference="local_world_aligned"):
        """``J̇ = d/dt J(q(t))`` of a frame's Jacobian along the velocity ``v``, in ``reference``.

        Pinocchio's ``getFrameJacobianTimeVariation``.  ``J a + J̇ v`` is the frame's spatial
        acceleration in ``"world"`` and ``"local"``, and its classical acceleration in
        ``"local_world_aligned"``.

        Parameters
        ----------
        q : array_like, shape (nq,) or (B, nq)
        v : array_like, shape (nv,) or (B, nv)
            The velocity along which ``J`` changes.
        frame : str or int
        reference : {"local_world_aligned", "world", "local"}
            The reference of the Jacobian that is differentiated.

        Returns
        -------
        ndarray, shape (6, nv) or (B, 6, nv)
            ``d/dt J(q(t))`` at ``q̇ = v``, rows ``[v; ω]``.
        """
        k, ref = self._frame_reference(frame, reference)
        return self._call(lambda q, v: self._frame_jacobian_dot(q, v, k, ref), q=q, v=v)
