"""The tuning constants of the compiled GA backend, each with the measurement that set it.

Every number here trades speed, not results: any value gives the same answers (to the bit,
for :data:`WIDTH`; to rounding, for :data:`ABA_MIN_DOF_COMPILED`).  The measurements are from
this project's 2-core machine; ``benchmarks/README.md`` has the commands.  The kernels read
:data:`WIDTH` when they compile, so the digest that names the cached kernels follows this file
(:func:`motordyn.dynamics.ga.compiled.kernels_algebra.numba_sources`): editing it recompiles them.

The contract's own bounds (:data:`motordyn.dynamics.contract.base.CHUNK_BYTES`, the memory
of a chunk of the numpy reference, and :data:`motordyn.dynamics.contract.solve.SMALL_BATCH`)
and the numpy reference's :data:`motordyn.dynamics.ga.aba.ABA_MIN_DOF_NUMPY` live with the
code they bound.
"""

from __future__ import annotations

__all__ = ["ABA_MIN_DOF_COMPILED", "FRESH_PAGES_BYTES", "PARALLEL_BATCH", "STREAM_BYTES", "WIDTH"]

#: states per block of the batch-SIMD kernels (:mod:`motordyn.dynamics.ga.compiled.kernels_simd`;
#: a multiple of the 8 doubles of an AVX-512 register).  The scratch of a block is ``W`` states
#: wide, a compile-time constant of each driver: ``WIDTH`` in the batch drivers even for a
#: shorter last block (with compile-time strides the compiler vectorizes
#: about four times as many loops; sized by the block's own count of states, τ and C ran 1.6x
#: slower; ``bench_batch_api.py --asm`` counts them), 1 in the one-state drivers (``*_one``:
#: one state's scratch is then contiguous, not one cache line per entry; the same arithmetic,
#: so the same bits)
WIDTH = 16

#: batches at least this large run on all of numba's threads, smaller ones on the calling thread.
#: The per-state modules' drivers come serial and parallel (on 2 cores, from 64 states the parallel
#: ones take about half the serial time; smaller batches gain little: ``bench_drivers.py``).  The
#: block terms (τ, M, C, q̈, M⁻¹ b, ∂H) have one batch driver, parallel, which a smaller batch runs
#: with numba's thread count at one (``driver._on_one_thread``); against a serial copy of it (ur5,
#: public calls, µs, least of three alternating runs): B = 2 τ 9.9 → 12.9, M 7.1 → 9.5; B = 8 τ
#: 14.8 → 14.7, M 12.3 → 10.4; B = 32 τ 34.9 → 24.3 (the parallel driver's scratch is hoisted out of
#: its loop over blocks; the serial copy allocated it at every block: benchmarks/README.md)
PARALLEL_BATCH = 64

#: an output above this many bytes is streamed past the caches
#: (:func:`motordyn.dynamics.ga.compiled.kernels_stream.stream_copy`); smaller ones are written
#: directly, so that they stay in the cache for the caller.  solo12 at B = 10⁴ (26 MB of ``M``),
#: one thread: 0.95 µs a state written directly, 0.80 streamed; below about 4 MB of output (the
#: 4 MiB L2 cache of this machine's cores) direct writes were faster
STREAM_BYTES = 8 * 2 ** 20

#: a new array larger than this comes from fresh pages (glibc serves any allocation above 32 MiB
#: by ``mmap``), which the OS zeroes at the first store to each; streamed stores save nothing there
#: and the copy through scratch costs more (talos ``M``, 115 MB, 1 thread: 5.7 µs a state streamed,
#: 4.1 written directly), so a new result above it is written directly.  A caller's ``out`` is
#: memory already in use: streamed (2.4 against 3.0 µs a state)
FRESH_PAGES_BYTES = 32 * 2 ** 20

#: ``nv`` from which the compiled kernels' forward_dynamics take the ABA
#: (:mod:`motordyn.dynamics.ga.compiled.kernels_aba`).  Measured on random revolute chains
#: (benchmarks/bench_aba.py's chains, 1 thread, load average 0.9), against the batch-SIMD
#: Cholesky route (:mod:`motordyn.dynamics.ga.compiled.kernels_simd_solve`): Cholesky/ABA 0.31 at
#: n = 16, 0.54 at 32, 0.84 at 48, 0.93 at 52, 1.02 at 56, 1.22 at 60, 1.42 at 72, 3.6 at 128:
#: the crossover is n ≈ 56 (it was 32 against the per-state Cholesky of before)
ABA_MIN_DOF_COMPILED = 56
