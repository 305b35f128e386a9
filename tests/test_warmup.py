"""``motordyn warmup``: every compiled kernel has a warm-up task, and the tasks fill numba's cache."""
import pytest

pytest.importorskip("numba")

from motordyn.cli.main import main  # noqa: E402
from motordyn.dynamics.ga.compiled import (kernels as K, kernels_aba as KA, kernels_derivatives as KD,  # noqa: E402
                                           kernels_simd as KS, kernels_simd_hamilton as KH, kernels_simd_solve as KL)

MODULES = (K, KA, KD, KS, KH, KL)
from motordyn.app import warmup  # noqa: E402


def test_every_driver_has_a_task():
    batch = set().union(*(m.PARALLEL for m in MODULES))
    one = set().union(*(m.SERIAL for m in MODULES)) - batch          # the one-state variants
    assert all(d.endswith("_one") for d in one) and {d[:-4] for d in one} <= batch
    assert batch | {"rollout"} == set(warmup.TASKS)
    assert len(warmup.TASKS) == len(set(warmup.TASKS))


@pytest.mark.parametrize("task, compilations", [("momenta", 2), ("energies", 2), ("mass_matrix", 2)])
def test_a_task_compiles_its_serial_and_parallel_drivers(task, compilations):
    """Every compilation of the task's driver: serial and parallel (a per-state module), or the
    one-state and the parallel one (a block module, compiled parallel only)."""
    warmup.warm_task(task)
    m = next(m for m in MODULES if task in m.PARALLEL)
    kernels = [k for k in (m.SERIAL.get(task), m.SERIAL.get(task + "_one"), m.PARALLEL[task]) if k is not None]
    assert len(kernels) == compilations and all(k.signatures for k in kernels)


@pytest.mark.slow
def test_warm_in_a_worker_process():
    seen = []
    res = warmup.warm(1, tasks=("momenta",), progress=lambda t, s: seen.append(t))
    assert res["processes"] == 1 and set(res["tasks"]) == {"momenta"} and seen == ["momenta"]
    assert res["tasks"]["momenta"] > 0 and res["total_s"] >= res["tasks"]["momenta"]


@pytest.mark.parametrize("call, match", [
    (lambda: warmup.warm_task("nope"), "task: unknown warm-up task 'nope'"),
    (lambda: warmup.warm(1, tasks=("rnea", "nope")), "tasks: unknown warm-up task"),
    (lambda: warmup.warm(0), "processes: expected at least 1"),
])
def test_bad_arguments_are_named(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_cli_refuses_zero_processes(capsys):
    with pytest.raises(SystemExit) as e:
        main(["warmup", "--processes", "0"])
    assert e.value.code == 2 and "--processes" in capsys.readouterr().err
