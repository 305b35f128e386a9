"""Settings of the benchmark: ops, robots, batches, goals, columns."""

#: the timed terms, by their ``Dynamics`` method names
OPS = ("inverse_dynamics", "mass_matrix", "coriolis_matrix", "forward_dynamics",
       "hamiltonian_gradient")
#: numba batch driver behind each op (``motordyn.dynamics.ga.compiled.kernels.SERIAL`` / ``PARALLEL``)
KERNEL = {"inverse_dynamics": "rnea", "mass_matrix": "mass_matrix", "coriolis_matrix": "coriolis",
          "forward_dynamics": "forward", "hamiltonian_gradient": "hamilton", "momenta": "momenta"}
#: ops with a batch function in Pinocchio (``pin.rneaInParallel``, ``pin.abaInParallel``): the
#: second anchor, timed at the largest batch; the others keep the per-call loop as their anchor
API_OPS = ("inverse_dynamics", "forward_dynamics")
#: thread counts of the batch-API comparison (Pinocchio's ``num_threads``, ``numba.set_num_threads``)
API_THREADS = (1, 2)
#: robots of the full run: names are robot sources (solo12 and talos: floating bases),
#: integers random revolute chains
FULL_ROBOTS = ("ur5", "panda", "solo12", "talos", 2, 4, 8, 16, 32, 64)
QUICK_ROBOTS = ("ur5", 8, 16, 32, 64)
FULL_BATCHES = (1, 100, 10000)
QUICK_BATCHES = (1, 100, 1000)
#: largest batch of the quick run
QUICK_MAX_BATCH = 1000
#: chains whose sizes the scaling slopes are fitted on
FIT_RANGE = (8, 64)
#: memory measurement: batch size and chain size
MEMORY_BATCH, MEMORY_N = 10000, 64
MEMORY_OPS = ("mass_matrix", "coriolis_matrix")
GIB = 2 ** 30

#: a ratio is stable when its per-round values (GA and Pinocchio timed in turn) spread by at most
#: this fraction, ``(max - min) / min``; rounds are added ``repeat`` at a time until it is, up to
#: ``MAX_ROUNDS_FACTOR × repeat`` rounds, and a ratio still above it is reported unstable, with
#: its spread and the load average, and decides no goal
STABLE_SPREAD = 0.15
MAX_ROUNDS_FACTOR = 4
#: the least log-log slope a fit of an O(n) (inverse, forward dynamics) or O(n²) (mass matrix)
#: term can have once the recursion, not the call overhead, dominates: below it the fit measured
#: the overhead or a disturbed run, and decides no goal
SLOPE_FLOOR = {"inverse_dynamics": 0.5, "forward_dynamics": 0.5, "mass_matrix": 1.0}

#: (key, description, goal, stretch goal): every goal is "value <= goal"
GOALS = (
    ("ratio:ur5:inverse_dynamics:large", "ur5 inverse_dynamics, large batch: GA/Pin", 1.0, 0.5),
    ("ratio:ur5:mass_matrix:large", "ur5 mass_matrix, large batch: GA/Pin", 1.0, 0.5),
    ("ratio:ur5:inverse_dynamics:1", "ur5 inverse_dynamics, one state: GA/Pin", 15.0, 3.0),
    ("slope:inverse_dynamics", "GA slope of inverse_dynamics vs n", 1.2, None),
    ("slope:forward_dynamics", "GA slope of forward_dynamics vs n", 1.2, None),
    ("slope:mass_matrix", "GA slope of mass_matrix vs n", 2.2, None),
    ("memory:mass_matrix", "peak RSS increase, mass_matrix B=10000 n=64 (GiB)", 2.0, None),
    ("memory:coriolis_matrix", "peak RSS increase, coriolis_matrix B=10000 n=64 (GiB)", 2.0, None),
)

COLUMNS = ("robot", "n", "op", "B", "ga_us_per_state", "pin_us_per_call", "ratio",
           "ga1_us_per_state", "ratio1", "pin_iface_us_per_state", "ga_numpy_us_per_state",
           "rel_err", "load1", "spread", "rounds",
           # the batch-API anchor (API_THREADS = 1 and 2 threads; the 1-thread GA is ga1_us_per_state)
           "pin_api1_us_per_state", "ratio_api1", "ga2_us_per_state", "pin_api2_us_per_state", "ratio_api2")
