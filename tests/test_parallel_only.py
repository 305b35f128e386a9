"""The block terms' batch drivers are compiled parallel only; a batch below ``PARALLEL_BATCH`` runs
them with numba's thread count at one (on the calling thread, as a serial driver would)."""
import numpy as np
import pytest

numba = pytest.importorskip("numba")

import motordyn  # noqa: E402
from motordyn.dynamics.ga.compiled import driver, kernels as K, kernels_simd as KS  # noqa: E402


def test_block_terms_have_no_serial_batch_driver():
    assert "rnea" not in KS.SERIAL and {"rnea_one", "mass_matrix_one", "coriolis_one"} <= set(KS.SERIAL)
    assert {"rnea", "mass_matrix", "coriolis", "forward", "mass_solve", "hamilton"} == driver._PARALLEL_ONLY
    assert "momenta" in K.SERIAL and "momenta" not in driver._PARALLEL_ONLY      # a per-state module's


def test_one_thread_sets_the_count_for_the_call_and_restores_it():
    seen = []
    before = numba.get_num_threads()
    driver._on_one_thread(lambda x: seen.append((x, numba.get_num_threads())), ("x",))
    assert seen == [("x", 1)] and numba.get_num_threads() == before
    with pytest.raises(ZeroDivisionError):
        driver._on_one_thread(lambda: 1 / 0, ())
    assert numba.get_num_threads() == before


@pytest.mark.parametrize("B, one_thread", [(2, True), (driver.PARALLEL_BATCH - 1, True), (driver.PARALLEL_BATCH, False)])
def test_small_batches_of_a_block_term_run_on_one_thread(monkeypatch, B, one_thread):
    dyn = motordyn.load("planar_2dof")
    rng = np.random.default_rng(0)
    q, v = dyn.random_configuration(rng, B), rng.standard_normal((B, dyn.nv))
    want = dyn.inverse_dynamics(q, v, v)                  # compiled (or loaded) before the count
    calls = []
    real = driver._on_one_thread
    monkeypatch.setattr(driver, "_on_one_thread", lambda entry, args: (calls.append(len(args[0])), real(entry, args)))
    got = dyn.inverse_dynamics(q, v, v)
    dyn.momenta(q, v)                                     # a per-state driver: serial below the threshold
    assert calls == ([B] if one_thread else []) and np.array_equal(got, want)
