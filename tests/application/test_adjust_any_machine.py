"""``adjust`` on machines other than seed 000: a rig on a link of the tool chain, readings
simulated here by ray-plane intersection on a known surface, the commands against the truth.

Independence: the sensor pose at the current axes is computed in this file, by a product of
exponentials written with scipy's rotations for the YAML machines and by Drake's
MultibodyPlant on the URDF for the URDF machine -- not by ``drillrivet.adjust`` nor
``drillrivet.runtime.fk``. The commanded tool axis is computed the same way.

Statistic (Monte Carlo coverage): per trial the commanded tool axis ``a`` (work frame) and the
true normal ``n`` give the tangent error ``e = T (a - n)`` (``T`` the 2x3 tangent basis of
``n``); with the reported normal covariance ``C`` (work frame, reading noise + calibration
covariance), ``d2 = e^T (T C T^T)^-1 e``. The reported 1-sigma region is the ellipse
``d2 <= chi2_2^-1(0.6827) = 2.2958``: its coverage must be 0.68 +- 0.03 over 1000 trials (the
binomial sd is 0.015). Per rotary axis, the z-score ``(command - ideal) / reported std`` (ideal:
the closed form on the true normal) must have ``|z| <= 1`` with the same coverage.
"""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

adj_mod = importlib.import_module("drillrivet.application.adjust")     # the module (drillrivet.application.adjust is the function)
from drillrivet.application.api import solve
from drillrivet.foundation.errors import DescriptionError, InvalidTargetError
from drillrivet.models.machine import load_machine
from drillrivet.models.rig import rig_from_dict
from drillrivet.foundation.rotations import tangent_basis

DATA = Path(__file__).parents[1] / "data"
SIGMA = 0.01                     # mm, reading noise
S_ORIGIN = 0.004                 # mm, calibration std of each origin coordinate
S_TILT = math.radians(0.004)     # rad, calibration std of each tilt
D2_1SIGMA = float(chi2.ppf(math.erf(1 / math.sqrt(2)), 2))     # 2.2958
P_1SIGMA = math.erf(1 / math.sqrt(2))                          # 0.6827
MOUNT_R = Rotation.from_euler("xyz", [10.0, -20.0, 35.0], degrees=True).as_matrix()
MOUNT_T = np.array([5.0, -3.0, 60.0])


# ------------------------------------------------------------------ an independent FK
def _poe(machine, chain, q):
    """4x4 product of exponentials (scipy rotations), base first; q in mm, rad."""
    g = np.eye(4)
    for j in chain:
        jt = machine.joints[j]
        h = np.eye(4)
        if jt.type == "revolute":
            R = Rotation.from_rotvec(np.asarray(jt.axis) * q[j]).as_matrix()
            h[:3, :3] = R
            h[:3, 3] = np.asarray(jt.point) - R @ np.asarray(jt.point)
        else:
            h[:3, 3] = np.asarray(jt.axis) * q[j]
        g = g @ h
    return g


def _q(machine, axes):
    return {j: (math.radians(axes[j]) if machine.is_rotary(j) else float(axes[j]))
            for j in machine.joints if j in axes}


class YamlFK:
    """The rig on a joint's link (frame: the tool frame at the zero pose, base axes)."""

    def __init__(self, machine, link):
        self.m = machine
        chain = list(machine.tool_chain)
        self.prefix = chain if link == "tool" else chain[:chain.index(link) + 1]
        self.X0 = np.eye(4)
        self.X0[:3, 3] = machine.tool_point

    def link_in_work(self, axes):
        """(R, p) of the link frame and (tool axis) in the work frame at axes (mm, deg)."""
        q = _q(self.m, axes)
        gw = _poe(self.m, self.m.work_chain, q)
        W = np.eye(4)
        W[:3, :3] = gw[:3, :3]
        W[:3, 3] = gw[:3, :3] @ self.m.work_origin + gw[:3, 3]
        L = np.linalg.inv(W) @ _poe(self.m, self.prefix, q) @ self.X0
        gt = np.linalg.inv(W) @ _poe(self.m, self.m.tool_chain, q)
        return L[:3, :3], L[:3, 3], gt[:3, :3] @ self.m.tool_axis


class DrakeFK:
    """The URDF machine's link frames from Drake's MultibodyPlant (metres -> mm)."""

    def __init__(self, machine, link, urdf):
        from pydrake.multibody.parsing import Parser
        from pydrake.multibody.plant import MultibodyPlant

        self.m = machine
        self.plant = MultibodyPlant(0.0)
        Parser(self.plant).AddModels(str(urdf))
        self.plant.Finalize()
        self.ctx = self.plant.CreateDefaultContext()
        self.link = self.plant.GetFrameByName(link)
        self.work = self.plant.GetFrameByName("table_top")
        self.spindle = self.plant.GetFrameByName("spindle")

    def link_in_work(self, axes):
        for j in ("X", "Y", "Z", "A", "C"):
            jt = self.plant.GetJointByName(j)
            if j in ("A", "C"):
                jt.set_angle(self.ctx, math.radians(axes[j]))
            else:
                jt.set_translation(self.ctx, axes[j] / 1000.0)
        X = self.plant.CalcRelativeTransform(self.ctx, self.work, self.link)
        S = self.plant.CalcRelativeTransform(self.ctx, self.work, self.spindle)
        return X.rotation().matrix(), 1000.0 * X.translation(), S.rotation().matrix() @ [0, 0, 1.0]


# ------------------------------------------------------------------ rig, surface, readings
def _layout(tip_in_link, R=None, t=None):
    """5 beams 45 mm around the tool axis, 80 mm above the tool tip, pointing down and slightly
    inward (link frame, the tool axis +z), as (origins, directions) in the sensor frame."""
    phi = np.radians([0.0, 72.0, 144.0, 216.0, 288.0])
    o_link = np.c_[45 * np.cos(phi), 45 * np.sin(phi), np.full(5, 80.0)] + tip_in_link
    d_link = np.c_[-0.12 * np.cos(phi), -0.12 * np.sin(phi), -np.ones(5)]
    d_link /= np.linalg.norm(d_link, axis=1, keepdims=True)
    R = MOUNT_R if R is None else R
    t = MOUNT_T if t is None else t
    return (o_link - t) @ R, d_link @ R                           # R^T (x - t) row-wise


def make_rig(link, tip_in_link=np.zeros(3), covariance=True, R=None, t=None):
    R = MOUNT_R if R is None else R
    t = MOUNT_T if t is None else t
    o, u = _layout(tip_in_link, R, t)
    beams = []
    for i in range(len(o)):
        b = {"name": f"B{i + 1}", "origin": o[i].tolist(), "direction": u[i].tolist()}
        if covariance:
            b["direction_basis"] = tangent_basis(u[i]).tolist()
            b["covariance"] = np.diag([S_ORIGIN ** 2] * 3 + [math.degrees(S_TILT) ** 2] * 2).tolist()
        beams.append(b)
    return rig_from_dict({"name": "test-rig", "reading_sigma": SIGMA, "beams": beams,
                          "mounting": {"link": link, "rotation": R.tolist(),
                                       "translation": t.tolist()}})


def readings(fk, axes, o_s, u_s, point, normal, Rm=None, tm=None):
    """Ray-plane intersection: beams (sensor frame) at axes against the plane (work frame)."""
    Rm = MOUNT_R if Rm is None else Rm
    tm = MOUNT_T if tm is None else tm
    R, p, _ = fk.link_in_work(axes)
    o_w = (R @ (Rm @ o_s.T + tm[:, None])).T + p
    u_w = (R @ Rm @ u_s.T).T
    return (normal @ point - o_w @ normal) / (u_w @ normal)


CASES = {
    # machine, rig link, target point (work frame, mm), nominal normal, true normal tilt (deg)
    "xyzac": (lambda: load_machine("xyzac"), "tool", np.zeros(3),
              [40.0, -25.0, 30.0], [0.30, -0.25, 0.92], lambda m, link: YamlFK(m, link)),
    "headhead": (lambda: load_machine("headhead"), "A", np.zeros(3),
                 [300.0, 150.0, 200.0], [-0.35, 0.20, 0.91], lambda m, link: YamlFK(m, link)),
    "tabletable-urdf": (lambda: load_machine(DATA / "tabletable.yaml"), "spindle",
                        np.array([0.0, 0.0, -100.0]), [20.0, 10.0, 15.0], [0.25, 0.30, 0.92],
                        lambda m, link: DrakeFK(m, link, DATA / "tabletable.urdf")),
}


#: the URDF case needs Drake (its independent FK)
NAMES = [pytest.param(n, marks=pytest.mark.drake) if n.endswith("urdf") else n for n in CASES]


def _setup(name):
    mk, link, tip, point, n0, fkf = CASES[name]
    m = mk()
    fk = fkf(m, link)
    n0 = np.array(n0) / np.linalg.norm(n0)
    point = np.array(point)
    current = dict(solve(point, n0, m).axes)
    # the true surface: 2 deg off the nominal normal
    n_true = Rotation.from_rotvec(np.radians(2.0) * tangent_basis(n0)[0]).apply(n0)
    return m, fk, link, tip, point, n_true, current


def _perturbed(o, u, rng):
    """A true rig drawn from the calibration covariance of the nominal one."""
    B = tangent_basis(u)                                  # (N, 2, 3)
    o = o + rng.normal(0, S_ORIGIN, o.shape)
    t = rng.normal(0, S_TILT, (len(u), 2))
    u = u + np.einsum("nk,nkj->nj", t, B)
    return o, u / np.linalg.norm(u, axis=1, keepdims=True)


def coverage(name, trials, seed=1):
    m, fk, link, tip, point, n_true, current = _setup(name)
    rig = make_rig(link, tip)
    o_s, u_s = _layout(tip)
    ideal = solve(point, n_true, m, current=current).axes
    rot = [a for a in m.axes if m.is_rotary(a)]
    rng = np.random.default_rng(seed)
    T = tangent_basis(n_true)
    inside = 0
    zin = {a: 0 for a in rot}
    d2s = []
    for _ in range(trials):
        o_t, u_t = _perturbed(o_s, u_s, rng)
        L = readings(fk, current, o_t, u_t, point, n_true) + rng.normal(0, SIGMA, len(o_s))
        a = adj_mod.adjust(rig, L, point, current, m, check=False)
        _, _, axis = fk.link_in_work(a.axes)
        e = T @ (axis - n_true)
        C = T @ a.normal_covariance @ T.T
        d2 = float(e @ np.linalg.solve(C, e))
        d2s.append(d2)
        inside += d2 <= D2_1SIGMA
        for ax in rot:
            zin[ax] += abs(a.axes[ax] - ideal[ax]) <= a.std[ax]
    return inside / trials, {ax: v / trials for ax, v in zin.items()}, np.array(d2s)


# ------------------------------------------------------------------ tests
@pytest.mark.parametrize("name", NAMES)
def test_readings_on_the_nominal_plane_give_the_nominal_commands(name):
    """Noise-free readings of the surface the current axes were solved for: the commands are
    the current axes, and the measured normal is the surface's (the frames agree with the
    independent FK)."""
    m, fk, link, tip, point, n_true, current = _setup(name)
    rig = make_rig(link, tip, covariance=False)
    o_s, u_s = _layout(tip)
    _, _, axis0 = fk.link_in_work(current)
    L = readings(fk, current, o_s, u_s, point, axis0)
    a = adj_mod.adjust(rig, L, point, current, m)
    assert np.linalg.norm(np.cross(a.normal, axis0)) < 1e-9 and a.normal @ axis0 > 0
    for ax in m.axes:
        assert a.axes[ax] == pytest.approx(current[ax], abs=1e-6)
    # and the readings agree with the package's own simulation
    np.testing.assert_allclose(adj_mod.simulate_readings(rig, current, point, axis0, m), L,
                               atol=1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_coverage_fast(name):
    """200 trials: the 1-sigma coverage within 3 binomial sd of 0.6827."""
    cov, z, d2 = coverage(name, 200, seed=7)
    tol = 3 * math.sqrt(P_1SIGMA * (1 - P_1SIGMA) / 200)
    assert abs(cov - P_1SIGMA) <= tol, (name, cov)
    for ax, v in z.items():
        assert abs(v - P_1SIGMA) <= tol, (name, ax, v)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_coverage_1000_trials(name):
    """The issue's claim: coverage 0.68 +- 0.03 over 1000 trials, for the tool axis (ellipse)
    and every rotary axis's reported std (|z| <= 1); and mean d2 = 2 (chi-square, 2 dof)."""
    cov, z, d2 = coverage(name, 1000, seed=11)
    assert abs(cov - 0.68) <= 0.03, (name, cov)
    for ax, v in z.items():
        assert abs(v - 0.68) <= 0.03, (name, ax, v)
    assert abs(d2.mean() - 2.0) < 0.25, (name, d2.mean())


def test_rig_on_an_intermediate_link():
    """The rig on headhead's C housing (not the spindle): A moves the tool axis against the
    sensor; the tool line at the current axes is where the normal is measured."""
    m = load_machine("headhead")
    fk = YamlFK(m, "C")
    rig = make_rig("C", covariance=False)
    o_s, u_s = _layout(np.zeros(3))
    point, n = np.array([100.0, -50.0, 80.0]), np.array([0.2, 0.1, 0.97])
    n /= np.linalg.norm(n)
    current = dict(solve(point, n, m).axes)
    n_true = Rotation.from_rotvec(np.radians(1.5) * tangent_basis(n)[1]).apply(n)
    L = readings(fk, current, o_s, u_s, point, n_true)
    a = adj_mod.adjust(rig, L, point, current, m)
    ideal = solve(point, n_true, m, current=current).axes
    for ax in m.axes:
        assert a.axes[ax] == pytest.approx(ideal[ax], abs=1e-6)


def test_inward_tool_axis_convention_gets_the_inward_normal(tmp_path):
    """A description whose tool axis points into the work (-z): the target direction is the
    inward normal, signed like the current tool axis."""
    from drillrivet.models.fields import data_file

    text = (data_file("xyzac_machine.yaml").read_text()
            .replace("tool: {point: T_tip, axis: [0, 0, 1]}", "tool: {point: T_tip, axis: [0, 0, -1]}")
            .replace("name: xyzac-table-table", "name: xyzac-inward"))
    f = tmp_path / "inward.yaml"
    f.write_text(text)
    m = load_machine(f)
    rig = make_rig("tool", covariance=False)
    point, n = np.array([10.0, 5.0, 0.0]), np.array([0.2, -0.1, 0.97])
    n /= np.linalg.norm(n)
    current = dict(solve(point, -n, m).axes)
    fk = YamlFK(m, "tool")
    o_s, u_s = _layout(np.zeros(3))
    L = readings(fk, current, o_s, u_s, point, n)
    a = adj_mod.adjust(rig, L, point, current, m)
    assert a.direction is not None and float(a.direction @ a.normal) == pytest.approx(-1.0)


def test_cli_adjust_on_a_shipped_machine(tmp_path, capsys):
    import json

    from drillrivet.cli.main import main

    m, fk, link, tip, point, n_true, current = _setup("xyzac")
    rig = make_rig(link, tip)
    rf = tmp_path / "rig.yaml"
    rig.dump(rf)
    cf = tmp_path / "current.json"
    cf.write_text(json.dumps(current))
    o_s, u_s = _layout(tip)
    L = readings(fk, current, o_s, u_s, point, n_true)
    rc = main(["adjust", "--machine", "xyzac", "--rig", str(rf), "--current", str(cf),
               "--point", *map(str, point), "--distances", *map(repr, L.tolist()), "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    ideal = solve(point, n_true, m, current=current).axes
    for ax in m.axes:
        assert d["axes"][ax] == pytest.approx(ideal[ax], abs=1e-6)
        assert d["std"][ax] is not None and d["std"][ax] >= 0


def test_errors_name_the_cause():
    m = load_machine("xyzac")
    with pytest.raises(DescriptionError, match="not on machine 'xyzac-table-table'.s tool chain"):
        adj_mod.sensor_to_work(m, make_rig("A"), {"X": 0, "Y": 0, "Z": 0, "A": 0, "C": 0})
    with pytest.raises(InvalidTargetError, match="needs axes C"):
        adj_mod.sensor_to_work(m, make_rig("tool"), {"X": 0, "Y": 0, "Z": 0, "A": 0})
    from drillrivet.models.rig import load_rig
    with pytest.raises(DescriptionError, match="mount the rig on a link of its tool chain"):
        adj_mod.adjust(load_rig(), [34.0] * 4, [0, 0, 0], {"X": 0}, m)
    with pytest.raises(DescriptionError, match="either effector"):
        rig_from_dict({"name": "r", "beams": [{"name": "a", "origin": [0, 0, 0], "direction": [0, 0, -1]}],
                       "mounting": {"link": "Z", "effector": "upper", "rotation": np.eye(3).tolist(),
                                    "translation": [0, 0, 0]}})


def test_link_mounting_round_trips_through_yaml(tmp_path):
    from drillrivet.models.rig import load_rig

    rig = make_rig("A")
    back = load_rig(rig.dump(tmp_path / "r.yaml"))
    assert back.mounting.link == "A" and back.mounting.effector is None
    np.testing.assert_array_equal(back.mounting.R, rig.mounting.R)
    np.testing.assert_array_equal(back.mounting.t, rig.mounting.t)


# ------------------------------------------------------------------ a law, any mounting
from hypothesis import given, settings, HealthCheck  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rotvec=st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3),
       shift=st.lists(st.floats(-20.0, 20.0), min_size=3, max_size=3),
       tilt=st.lists(st.floats(-4.0, 4.0), min_size=2, max_size=2),
       machine=st.sampled_from(["xyzac", "headhead"]))
def test_noise_free_readings_give_the_ideal_commands_for_any_mounting(rotvec, shift, tilt, machine):
    """For any mounting (rotation up to 0.3 rad, translation up to 20 mm about the test's) and
    any plane within 4 deg of the nominal one, noise-free readings give the closed form's axes
    for the true normal (1e-6 mm / deg)."""
    Rm = Rotation.from_rotvec(rotvec).as_matrix() @ MOUNT_R
    tm = MOUNT_T + np.array(shift)
    mk, link, tip, point, n0, fkf = CASES[machine]
    m = _machines(machine)
    fk = fkf(m, link)
    n0 = np.array(n0) / np.linalg.norm(n0)
    current = dict(solve(np.array(point), n0, m).axes)
    T = tangent_basis(n0)
    n_true = Rotation.from_rotvec(np.radians(tilt[0]) * T[0] + np.radians(tilt[1]) * T[1]).apply(n0)
    o_s, u_s = _layout(tip, Rm, tm)
    L = readings(fk, current, o_s, u_s, np.array(point), n_true, Rm, tm)
    a = adj_mod.adjust(make_rig(link, tip, covariance=False, R=Rm, t=tm), L, np.array(point),
                       current, m)
    ideal = solve(np.array(point), n_true, m, current=current).axes
    for ax in m.axes:
        assert a.axes[ax] == pytest.approx(ideal[ax], abs=1e-6), ax


_MACHINES = {}


def _machines(name):
    if name not in _MACHINES:
        _MACHINES[name] = CASES[name][0]()
    return _MACHINES[name]
