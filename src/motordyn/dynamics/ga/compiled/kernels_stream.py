"""Non-temporal ("streaming") stores, for a block driver's output larger than the caches.

A store to a line that is not in the cache first reads that line from memory (a read for
ownership), and the line goes back to memory later: a batch's output crosses the memory bus
twice.  A non-temporal store writes whole lines past the caches without reading them.  numba
has no such store, so :func:`stream_copy` is built from two LLVM instructions:

- a store of ``<4 x double>`` with ``!nontemporal`` metadata, 32-byte aligned (x86-64:
  ``vmovntpd``/``vmovntps``; aarch64: ``stnp``; elsewhere LLVM's plain store);
- a ``seq_cst`` fence after the block's stores (x86-64: ``mfence``), which orders them before
  anything the thread does next: streamed stores are weakly ordered on x86.

On solo12 at B = 10⁴ (26 MB of ``M``), one thread, the mass-matrix driver took 0.95 µs a state
writing its output directly and 0.80 µs building each block in scratch and streaming it out;
below about 4 MB of output (the 4 MiB L2 cache of this machine's cores) direct writes were
faster, as the output then stays in the cache (``benchmarks/README.md``, "Streaming M").
"""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from motordyn.dynamics.ga.compiled.kernels_algebra import JIT



@intrinsic
def _stream4(typingctx, dst, i, src, j):
    """``dst.flat[i:i+4] = src.flat[j:j+4]`` by one non-temporal store (``dst + i`` 32-byte aligned)."""
    def codegen(context, builder, sig, args):
        d = context.make_array(sig.args[0])(context, builder, args[0])
        s = context.make_array(sig.args[2])(context, builder, args[2])
        vec = ir.VectorType(ir.DoubleType(), 4).as_pointer()
        x = builder.load(builder.bitcast(builder.gep(s.data, [args[3]]), vec), align=8)
        st = builder.store(x, builder.bitcast(builder.gep(d.data, [args[1]]), vec), align=32)
        st.set_metadata("nontemporal", builder.module.add_metadata([ir.IntType(32)(1)]))
        return context.get_dummy_value()
    return types.void(dst, types.intp, src, types.intp), codegen


@intrinsic
def _fence(typingctx):
    """A sequentially consistent fence (x86-64: ``mfence``, which also orders streamed stores)."""
    def codegen(context, builder, sig, args):
        builder.fence("seq_cst")
        return context.get_dummy_value()
    return types.void(), codegen


@njit(inline="always", **JIT)
def stream_copy(dst, i0, src, n):
    """``dst.flat[i0:i0+n] = src.flat[:n]``: plain stores up to the first 32-byte boundary of
    ``dst``, then non-temporal stores of 4 doubles, plain stores for the rest; then a fence.

    ``dst`` and ``src`` are C-contiguous float64 arrays; the values are copied exactly (a ``dst``
    not aligned to 8 bytes never reaches a boundary: plain stores throughout).
    """
    d, s = dst.reshape(-1), src.reshape(-1)
    head = (dst.ctypes.data + 8 * i0) % 32
    k = 0
    while k < n and (head + 8 * k) % 32 != 0:
        d[i0 + k] = s[k]
        k += 1
    while k + 4 <= n:
        _stream4(d, i0 + k, s, k)
        k += 4
    while k < n:
        d[i0 + k] = s[k]
        k += 1
    _fence()
