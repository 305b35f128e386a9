"""Refused inputs: URDF errors name the file, the element and the reason; interface errors
name the argument; a singular mass matrix is refused with the configuration."""
import re
from functools import partial

import numpy as np
import pytest

import motordyn
from motordyn import SingularMassMatrixError, URDFError, read_urdf

BACKENDS = ("ga", "pinocchio")
LOADERS = {"read_urdf": read_urdf,
           "load-ga": partial(motordyn.load, backend="ga"),
           "load-pinocchio": partial(motordyn.load, backend="pinocchio")}
loaders = pytest.mark.parametrize("loader", LOADERS.values(), ids=LOADERS.keys())

# ------------------------------------------------------------------ URDF snippets
INERTIA = 'ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"'


def robot(*elements):
    return f'<robot name="t">{"".join(elements)}</robot>'


def link(name, mass='value="1"', inertia=INERTIA):
    return (f'<link name="{name}"><inertial><mass {mass}/><inertia {inertia}/>'
            "</inertial></link>")


def joint(name, parent, child, kind='type="continuous"', inner=""):
    return (f'<joint name="{name}" {kind}><parent link="{parent}"/>'
            f'<child link="{child}"/>{inner}</joint>')


def write(tmp_path, text):
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    return path


def message(path, element, reason):
    """Regex of ``"<file>: <element>: ... <reason>"``."""
    return f"^{re.escape(str(path))}: {element}: .*{reason}"


def one_joint(inner="", kind='type="continuous"', **child):
    return robot('<link name="l1"/>', link("l2", **child), joint("j1", "l1", "l2", kind, inner))


ENTITIES = '<!ENTITY lol0 "lol">' + "".join(
    f'<!ENTITY lol{k} "{f"&lol{k - 1};" * 10}">' for k in range(1, 10))
BOMB = f'<?xml version="1.0"?><!DOCTYPE robot [{ENTITIES}]><robot name="&lol9;"/>'

REFUSED = {  # id: (document, element, reason)
    "unknown-type": (one_joint(kind='type="ball"'), "joint 'j1'", "unknown joint type 'ball'"),
    "malformed-xml": ('<robot name="t"><link name="l1"></robot>', "malformed XML",
                      r"mismatched tag: line 1"),
    "root-not-robot": ('<sdf><link name="l1"/></sdf>', "<sdf>", "root element is not <robot>"),
    "joint-without-type": (one_joint(kind=""), "joint 'j1'", "missing required attribute 'type'"),
    "mass-without-value": (one_joint(mass=""), "link 'l2'/inertial/mass",
                           "missing required attribute 'value'"),
    "inertia-without-izz": (one_joint(inertia=INERTIA.replace('izz="1"', "")),
                            "link 'l2'/inertial/inertia", "missing required attribute 'izz'"),
    "link-without-name": (robot('<link name="l1"/>', "<link/>"), "<link>",
                          "missing required attribute 'name'"),
    "xyz-not-number": (one_joint('<origin xyz="0 a 0"/>'), "joint 'j1'/origin",
                       "xyz='0 a 0' is not a list of 3 numbers"),
    "mass-not-number": (one_joint(mass='value="heavy"'), "link 'l2'/inertial/mass",
                        "value='heavy' is not a list of 1 numbers"),
    "xyz-two-numbers": (one_joint('<axis xyz="0 1"/>'), "joint 'j1'/axis",
                        "xyz='0 1' is not a list of 3 numbers"),
    "xyz-nan": (one_joint('<origin xyz="0 nan 0"/>'), "joint 'j1'/origin",
                "xyz='0 nan 0' is not a list of 3 numbers"),
    "mass-empty": (one_joint(mass='value=""'), "link 'l2'/inertial/mass", "value=''.*number"),
    "axis-empty": (one_joint('<axis xyz=""/>'), "joint 'j1'/axis", "xyz=''.*number"),
    "unknown-link": (robot('<link name="l1"/>', joint("j1", "l1", "l9")), "joint 'j1'/child",
                     "unknown link 'l9'"),
    "two-parents": (robot('<link name="l1"/>', '<link name="l2"/>', link("l3"),
                          joint("j1", "l1", "l3"), joint("j2", "l2", "l3")),
                    "joint 'j2'", "link 'l3' has two parents"),
    "cycle": (robot(link("l1"), link("l2"), joint("j1", "l1", "l2"), joint("j2", "l2", "l1")),
              "<robot>", "every link has a parent: a cycle"),
    "detached-cycle": (robot('<link name="l1"/>', link("l2"), link("l3"),
                             joint("j1", "l2", "l3"), joint("j2", "l3", "l2")),
                       "link 'l2'", r"not reachable from the root \(a cycle\)"),
    "negative-mass": (one_joint(mass='value="-1"'), "link 'l2'/inertial/mass", "negative mass -1"),
    "inertia-not-psd": (one_joint(inertia=INERTIA.replace('ixx="1"', 'ixx="-1"')),
                        "link 'l2'/inertial/inertia", "not positive semi-definite"),
    "zero-axis": (one_joint('<axis xyz="0 0 0"/>'), "joint 'j1'/axis", "zero axis"),
    "entity-bomb": (BOMB, "refused unsafe XML", "Entit"),
    "robot-without-name": ('<robot><link name="l1"/></robot>', "<robot>", "missing required attribute 'name'"),
    "duplicate-joint": (robot('<link name="l1"/>', link("l2"), link("l3"), joint("j", "l1", "l2"),
                              joint("j", "l2", "l3")), "joint 'j'", "duplicate joint name"),
    "duplicate-link": (robot('<link name="l1"/>', link("l2"), link("l2"), joint("j1", "l1", "l2")),
                       "link 'l2'", "duplicate link name"),
    "empty-link-name": (robot('<link name=""/>', link("l2"), joint("j1", "", "l2")), "<link>",
                        "empty link name"),
    "revolute-without-limit": (one_joint(kind='type="revolute"'), "joint 'j1'", "missing <limit>"),
    "limit-without-effort": (one_joint('<limit lower="0" upper="1" velocity="1"/>'), "joint 'j1'/limit",
                             "missing required attribute 'effort'"),
    "effort-not-number": (one_joint('<limit effort="x" velocity="1"/>'), "joint 'j1'/limit",
                          "effort='x' is not a list of 1 numbers"),
    "dynamics-empty": (one_joint("<dynamics/>"), "joint 'j1'/dynamics", "neither 'damping' nor 'friction'"),
    "damping-not-number": (one_joint('<dynamics damping="1_0"/>'), "joint 'j1'/dynamics",
                           "damping='1_0' is not"),
    "safety-without-k-velocity": (one_joint('<safety_controller k_position="1"/>'),
                                  "joint 'j1'/safety_controller", "missing required attribute 'k_velocity'"),
    "calibration-not-number": (one_joint('<calibration rising="up"/>'), "joint 'j1'/calibration",
                               "rising='up' is not"),
    "origin-xyz-empty": (one_joint('<origin xyz=""/>'), "joint 'j1'/origin", "xyz='' is not a list of 3"),
}

# numbers as urdfdom's strToDouble reads them: what it refuses (Pinocchio then loads the link
# massless, or refuses the file), motordyn refuses naming the attribute
NOT_URDF_NUMBERS = {"underscore": "1_000", "arabic-indic": "\u0663", "fullwidth": "\uff15",
                    "minus-sign": "\u22121", "trailing-space": "2 ", "trailing-tab": "2\t",
                    "trailing-tab-ref": "2&#9;", "trailing-newline": "2\n", "hex-float": "0x1p1",
                    "inf": "inf", "nan": "nan", "overflow": "1e400", "bare-exponent": "1e",
                    "suffix": "2f", "fortran-exponent": "1d0", "empty": "", "comma": "1,5"}
URDF_NUMBERS = {"leading-space": (" 2", 2.0), "leading-tab": ("\t2", 2.0), "leading-tab-ref": ("&#9;2", 2.0),
                "trailing-dot": ("2.", 2.0), "leading-dot": (".5", 0.5), "plus": ("+2", 2.0),
                "exponent": ("1E+1", 10.0), "underflow": ("1e-400", 0.0)}
VECTORS_REFUSED = {"inner-tab": "0\t0 0.5", "inner-tab-ref": "0&#9;0 0.5", "trailing-tab": "0 0 0.5&#9;",
                   "commas": "0,0,0.5", "hex": "0 0 0x1p-1", "inf": "0 0 inf", "underscore": "0 0 1_0",
                   "inner-newline": "0\n0 0.5"}
VECTORS = {"trailing-space": "0 0 0.5 ", "leading-space": " 0 0 0.5", "double-space": "0  0 0.5",
           "piece-with-leading-tab": "0 0 &#9;0.5"}


@loaders
@pytest.mark.parametrize("key", ["mass", "ixx"])
@pytest.mark.parametrize("text", NOT_URDF_NUMBERS.values(), ids=NOT_URDF_NUMBERS.keys())
def test_number_urdfdom_refuses(tmp_path, loader, key, text):
    doc = (one_joint(mass=f'value="{text}"') if key == "mass"
           else one_joint(inertia=INERTIA.replace('ixx="1"', f'ixx="{text}"')))
    path = write(tmp_path, doc)
    element = "link 'l2'/inertial/" + ("mass" if key == "mass" else "inertia")
    attr = "value" if key == "mass" else "ixx"
    with pytest.raises(URDFError, match=message(path, element, f"attribute {attr}=.* is not a list of 1")):
        loader(path)


@pytest.mark.parametrize("text, value", URDF_NUMBERS.values(), ids=URDF_NUMBERS.keys())
def test_number_urdfdom_accepts(tmp_path, text, value):
    import pinocchio as pin
    path = write(tmp_path, one_joint(mass=f'value="{text}"'))
    assert read_urdf(path).mass[0] == value == pin.buildModelFromUrdf(str(path)).inertias[1].mass


@pytest.mark.parametrize("text", VECTORS_REFUSED.values(), ids=VECTORS_REFUSED.keys())
def test_vector_urdfdom_refuses(tmp_path, text):
    import pinocchio as pin
    path = write(tmp_path, one_joint(f'<origin xyz="{text}"/>'))
    with pytest.raises(URDFError, match=message(path, "joint 'j1'/origin", "xyz=.* is not a list of 3")):
        read_urdf(path)
    with pytest.raises(ValueError):                  # urdfdom refuses the file: Pinocchio raises
        pin.buildModelFromUrdf(str(path))


@pytest.mark.parametrize("text", VECTORS.values(), ids=VECTORS.keys())
def test_vector_urdfdom_accepts(tmp_path, text):
    import pinocchio as pin
    path = write(tmp_path, one_joint(f'<origin xyz="{text}"/>'))
    np.testing.assert_array_equal(read_urdf(path).frames, read_urdf(write(tmp_path, one_joint(
        '<origin xyz="0 0 0.5"/>'))).frames)
    assert pin.buildModelFromUrdf(str(path)).jointPlacements[1].translation[2] == 0.5


@loaders
@pytest.mark.parametrize("text, element, reason", REFUSED.values(), ids=REFUSED.keys())
def test_refused_urdf(tmp_path, loader, text, element, reason):
    path = write(tmp_path, text)
    with pytest.raises(URDFError, match=message(path, element, reason)):
        loader(path)


@loaders
def test_missing_file(tmp_path, loader):
    path = tmp_path / "missing.urdf"
    with pytest.raises(URDFError, match=f"^{re.escape(str(path))}: .*[Nn]o such"):
        loader(path)


@loaders
def test_triangle_inequality_warns(tmp_path, loader):
    path = write(tmp_path, one_joint(inertia='ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="1"'))
    with pytest.warns(UserWarning, match=f"^{re.escape(str(path))}: principal moments break the "
                      "triangle inequality .*link 'l2'"):
        assert loader(path).n == 1


MIMIC = robot('<link name="l1"/>', link("l2"), link("l3"), joint("j1", "l1", "l2"),
              joint("j2", "l2", "l3", inner='<mimic joint="j1"/>'))


@loaders
def test_mimic_independent_on_request_warns(tmp_path, loader):
    path = write(tmp_path, MIMIC)
    with pytest.warns(UserWarning, match=f"^{re.escape(str(path))}: mimic joints .*j2"):
        assert loader(path, mimic="independent").n == 2


@loaders
def test_mimic_couples_by_default(tmp_path, loader):
    dyn = loader(write(tmp_path, MIMIC))
    assert dyn.n == 1 and dyn.joint_names == ("j1",)


@loaders
def test_mimic_refused_on_request(tmp_path, loader):
    path = write(tmp_path, MIMIC)
    with pytest.raises(URDFError, match=message(path, "joint 'j2'", "mimic joints refused")):
        loader(path, mimic="error")


# ------------------------------------------------------------------ interface errors
@pytest.fixture(scope="module", params=BACKENDS)
def planar(request):
    return motordyn.load("planar_2dof", backend=request.param)


@pytest.fixture(scope="module", params=BACKENDS)
def spherical(request):
    return motordyn.load("spherical_4dof", backend=request.param)


ARGS = [("inverse_dynamics", ("q", "v", "a")), ("forward_dynamics", ("q", "v", "tau")),
        ("velocities", ("q", "p")), ("mass_matrix", ("q",))]
METHOD_ARG = [(m, names, arg) for m, names in ARGS for arg in names]
method_arg = pytest.mark.parametrize("method, names, arg", METHOD_ARG,
                                     ids=[f"{m}-{a}" for m, _, a in METHOD_ARG])
GOOD = np.array([0.3, -0.2])


@method_arg
@pytest.mark.parametrize("shape", [(3,), (2, 3), (1, 2, 2)])
def test_wrong_shape(planar, method, names, arg, shape):
    kwargs = {name: GOOD for name in names} | {arg: np.zeros(shape)}
    with pytest.raises(ValueError, match=f"^{arg}: expected shape " + re.escape("(2,) or (B, 2)")):
        getattr(planar, method)(**kwargs)


@method_arg
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_not_finite(planar, method, names, arg, bad):
    kwargs = {name: GOOD for name in names} | {arg: np.array([0.1, bad])}
    with pytest.raises(ValueError, match=f"^{arg}: contains NaN or inf"):
        getattr(planar, method)(**kwargs)


def test_mismatched_batch(planar):
    with pytest.raises(ValueError, match="^v: batch size 4 does not match 3"):
        planar.inverse_dynamics(np.zeros((3, 2)), np.zeros((4, 2)), GOOD)


def reported_configuration(msg):
    return np.array(re.search(r"q = \[([^\]]*)\]", msg).group(1).split(), dtype=float)


SINGULAR = [[0.3, 0.0, 0.2, 0.5], [1.0, 0.0, 1.0, 1.0], [0.5, 0.0, 0.5, 1.0], [0.0, 0.0, 0.0, 1.0],
            [0.3, 0.4, 0.2, 0.0]]
SOLVES = ["forward_dynamics", "velocities"]


def solve(dyn, method, q):
    rest = [np.ones_like(q)] * (2 if method == "forward_dynamics" else 1)
    return getattr(dyn, method)(q, *rest)


@pytest.mark.parametrize("method", SOLVES)
@pytest.mark.parametrize("q", SINGULAR)
def test_singular_mass_matrix(spherical, method, q):
    with pytest.raises(SingularMassMatrixError, match="mass matrix singular") as err:
        solve(spherical, method, np.array(q))
    assert isinstance(err.value, ValueError)
    np.testing.assert_allclose(reported_configuration(str(err.value)), q)


@pytest.mark.parametrize("method", SOLVES)
def test_singular_mass_matrix_names_batch_index(spherical, method):
    Q = np.array([[0.3, 0.4, 0.2, 0.5], SINGULAR[0], [0.1, 0.7, -0.2, 0.5]])
    with pytest.raises(SingularMassMatrixError, match=r"\(batch index 1; 1 of 3 states refused\)") as err:
        solve(spherical, method, Q)
    np.testing.assert_allclose(reported_configuration(str(err.value)), SINGULAR[0])


def test_unknown_robot():
    with pytest.raises(ValueError, match="no_such_robot"):
        motordyn.load("no_such_robot")


def test_unknown_backend():
    with pytest.raises(ValueError, match="^backend: .*'matlab'"):
        motordyn.load("planar_2dof", backend="matlab")


#: (lo, hi) rows around every branch of the rule: pivots not positive or not finite, a ratio at,
#: just over and far over the √MAX_CONDITION bound, one whose square overflows
RULE_ROWS = [(1.0, 1.0), (0.0, 1.0), (-1.0, 1.0), (np.nan, 1.0), (1.0, np.nan), (1.0, np.inf), (np.inf, np.inf),
             (1e-6, 1.0), (1e-6 * (1 - 1e-15), 1.0), (1e-7, 1.0), (1e-300, 1e300), (5e-324, 1.0), (2.0, 3.0)]


@pytest.mark.parametrize("size", [1, 3, 40])
def test_refused_any_is_the_diagonal_rule(size):
    """The small-batch path of refused_any (Python floats) and the numpy rule refuse the same states."""
    from motordyn.dynamics.contract.solve import SMALL_BATCH, diagonal_rule, refused_any
    assert (size > SMALL_BATCH) == (size == 40)
    rng = np.random.default_rng(7)
    for row in RULE_ROWS:
        diag = np.tile(rng.uniform(0.5, 2.0, 2), (size, 1))
        diag[rng.integers(size)] = row
        assert refused_any(diag) == bool(diagonal_rule(diag[:, 0], diag[:, 1]).any()), row


def test_the_rule_is_one_function_numpy_and_compiled_alike():
    """solve.refused (the rule), its array form diagonal_rule, and its jitted copy in compiled code
    give the same verdict on every edge row."""
    from motordyn.dynamics.contract.solve import MAX_CONDITION, diagonal_rule, refused
    rows = np.array(RULE_ROWS)
    verdicts = [refused(lo, hi, MAX_CONDITION) for lo, hi in RULE_ROWS]
    assert verdicts == diagonal_rule(rows[:, 0], rows[:, 1]).tolist()
    assert True in verdicts and False in verdicts
    pytest.importorskip("numba")
    from motordyn.dynamics.ga.compiled.singular import refused as compiled
    assert compiled.py_func is refused                                   # the same function, jitted
    assert [compiled(lo, hi, MAX_CONDITION) for lo, hi in RULE_ROWS] == verdicts
