"""Normal measurement and its fault test: behaviours mutation testing found unchecked (issue 16)."""

import numpy as np
import pytest
from scipy.stats import chi2

from drillrivet.calibration.normal import measure_normal
from drillrivet.foundation.errors import DrillrivetError, FaultyReadingError, MeasurementError, SurfaceModelError

SIGMA = 0.01


def _head(n=6, radius=40.0):
    """An untilted, centred head: n beams on a circle about the z axis, all pointing along -z."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    o = np.c_[radius * np.cos(t), radius * np.sin(t), np.zeros(n)]
    u = np.tile([0.0, 0.0, -1.0], (n, 1))
    return o, u


def _height_chi2(o, L, sigma):
    """Independent statistic: the head is untilted and every beam is along z, so a reading is
    a height; least squares of the spot heights on (1, x, y) gives the residuals, and the
    chi-square is their sum of squares over sigma^2 (equal noise: OLS = GLS)."""
    z = -L
    A = np.c_[np.ones(len(o)), o[:, 0], o[:, 1]]
    coef, *_ = np.linalg.lstsq(A, z, rcond=None)
    e = z - A @ coef
    return float(e @ e / sigma ** 2)


def test_fault_statistic_equals_independent_formula_untilted_centred_head():
    """Mutant: the statistic computed from uncentred points (1067 -> 623 in the review)."""
    o, u = _head(4)
    L = np.full(4, 35.0)
    L[1] += 0.3                                        # a 0.3 mm fault on one of 4 beams
    with pytest.raises(FaultyReadingError) as e:
        measure_normal((o, u), L, sigma=SIGMA)
    assert e.value.statistic == pytest.approx(_height_chi2(o, L, SIGMA), rel=1e-3)
    rng = np.random.default_rng(3)                     # clean readings, 6 beams: passes
    o6, u6 = _head(6)
    noisy = 35.0 + rng.normal(0, SIGMA, 6)
    m = measure_normal((o6, u6), noisy, sigma=SIGMA)
    assert m.statistic == pytest.approx(_height_chi2(o6, noisy, SIGMA), rel=1e-6)


def test_fault_statistic_with_offset_head_is_translation_invariant():
    """The statistic does not depend on where the head frame's origin is (centring)."""
    o, u = _head(5)
    rng = np.random.default_rng(4)
    L = 30.0 + rng.normal(0, SIGMA, 5)
    a = measure_normal((o, u), L, sigma=SIGMA)
    b = measure_normal((o + [200.0, -150.0, 80.0], u), L, sigma=SIGMA)
    assert a.statistic == pytest.approx(_height_chi2(o, L, SIGMA), rel=1e-6)
    assert b.statistic == pytest.approx(a.statistic, rel=1e-6)


@pytest.mark.parametrize("n", [5, 7])
def test_after_exclusion_dof_and_threshold_are_those_of_the_remaining_beams(n):
    o, u = _head(n)
    rng = np.random.default_rng(n)
    L = 35.0 + rng.normal(0, SIGMA, n)
    L[2] += 1.0
    alpha = 1e-3
    m = measure_normal((o, u), L, sigma=SIGMA, alpha=alpha)
    assert m.excluded == ("L3",)
    assert m.dof == (n - 1) - 3
    assert m.threshold == pytest.approx(chi2.ppf(1 - alpha, m.dof), rel=1e-12)
    assert m.statistic == pytest.approx(_height_chi2(np.delete(o, 2, 0), np.delete(L, 2), SIGMA),
                                        rel=1e-6)


def test_one_fault_and_two_fault_messages_are_told_apart():
    o, u = _head(6)
    L = np.full(6, 35.0)
    L[0] += 1.0
    L[3] += 0.7
    with pytest.raises(FaultyReadingError, match="more than one reading is faulty"):
        measure_normal((o, u), L, sigma=SIGMA)
    o4, u4 = _head(4)
    L4 = np.full(4, 35.0)
    L4[1] += 1.0
    with pytest.raises(FaultyReadingError, match="cannot be isolated"):
        measure_normal((o4, u4), L4, sigma=SIGMA)


@pytest.mark.parametrize("alpha", [0.0, 1.0])
def test_alpha_of_zero_or_one_refused(alpha):
    o, u = _head(5)
    with pytest.raises(MeasurementError, match="alpha"):
        measure_normal((o, u), np.full(5, 35.0), sigma=SIGMA, alpha=alpha)


def test_sigma_zero_refused():
    o, u = _head(5)
    with pytest.raises(MeasurementError):
        measure_normal((o, u), np.full(5, 35.0), sigma=0.0)


def test_reading_of_exactly_zero_refused():
    o, u = _head(5)
    L = np.full(5, 35.0)
    L[4] = 0.0
    with pytest.raises(MeasurementError, match="L5"):
        measure_normal((o, u), L, sigma=SIGMA)


@pytest.mark.parametrize("rig, match", [
    ("not a rig", "rig"),
    ((np.zeros((4, 3)), np.zeros((3, 3))), "rig"),
    ((np.zeros((4, 2)), np.zeros((4, 2))), "rig"),
    ((np.zeros((4, 3)), np.r_[[[0, 0, -1.0]] * 3, [[0, 0, 0.0]]]), "direction"),
    ((np.r_[[[0, 0, 0.0]] * 3, [[np.nan, 0, 0]]], np.tile([0, 0, -1.0], (4, 1))), "finite"),
    ((np.zeros((4, 3)), np.r_[[[0, 0, -1.0]] * 3, [[0, np.inf, 0]]]), "finite"),
])
def test_every_rig_validation_path_raises_its_typed_error(rig, match):
    with pytest.raises(MeasurementError, match=match):
        measure_normal(rig, np.full(4, 35.0), sigma=SIGMA)


def test_rig_errors_are_drillrivet_errors():
    with pytest.raises(DrillrivetError):
        measure_normal(42, [1.0, 2.0, 3.0], sigma=SIGMA)


def test_measured_point_is_where_the_at_line_meets_the_plane():
    """The point is the intersection of the ``at`` line with the fitted plane (an oblique line:
    no component of its direction is 1 or 0 but one)."""
    o, u = _head(5)
    L = 35.0 + 0.02 * o[:, 0] / 40.0                    # a slightly tilted plane
    a0, a = np.array([3.0, -2.0, 0.0]), np.array([0.2, -0.1, -1.0])
    m = measure_normal((o, u), L, sigma=SIGMA, at=(a0, a))
    t = (m.d - m.normal @ a0) / (m.normal @ a)          # independent: n . (a0 + t a) = d
    assert np.allclose(m.point, a0 + t * a, atol=1e-9)
    assert m.normal @ m.point == pytest.approx(m.d, abs=1e-9)


def test_measurement_is_frozen_and_serialises_with_and_without_curvature():
    import dataclasses

    from drillrivet.calibration.surface import paraboloid_readings

    o, u = _head(6)
    m = measure_normal((o, u), np.full(6, 35.0), sigma=SIGMA)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.normal = None
    assert m.to_dict()["curvature"] is None
    L = paraboloid_readings(o, u, [0, 0, -35.0], [0, 0, 1.0], 1e-3, 1e-3, [1, 0, 0], kn=1e-3)
    c = measure_normal((o, u), L, sigma=SIGMA, curvature={"radius": 1000.0}).to_dict()["curvature"]
    assert c["radius_mm"] == pytest.approx(1000.0)


def test_rig_shape_errors_name_the_expected_arrays():
    for rig in ((np.zeros((4, 2)), np.zeros((4, 2))), (np.zeros((4, 3)), np.zeros((3, 3)))):
        with pytest.raises(MeasurementError, match=r"expected two \(N, 3\) arrays"):
            measure_normal(rig, np.full(4, 35.0), sigma=SIGMA)


@pytest.mark.parametrize("at", [42, (["a", "b", "c"], [0, 0, -1.0]), ([0, 0, 0], [0, 0, 0])])
def test_bad_at_line_is_a_measurement_error(at):
    o, u = _head(5)
    with pytest.raises(MeasurementError, match="at: expected"):
        measure_normal((o, u), np.full(5, 35.0), sigma=SIGMA, at=at)


def test_rig_reading_sigma_of_zero_is_refused():
    import dataclasses

    from drillrivet.models.rig import load_rig

    rig = dataclasses.replace(load_rig(), reading_sigma=0.0)
    with pytest.raises(MeasurementError, match="reading_sigma"):
        measure_normal(rig, np.full(len(rig.origins), 34.0))


def test_isotropic_fit_needs_five_beams_and_four_are_told_to_pass_the_curvature():
    from drillrivet.calibration.surface import paraboloid_readings

    o4, u4 = _head(4)
    with pytest.raises(MeasurementError, match="pass the curvature"):
        measure_normal((o4, u4), np.full(4, 35.0), sigma=SIGMA, curvature="fit")
    o, u = _head(4)
    o, u = np.vstack([o, [[0.0, 0.0, 0.0]]]), np.vstack([u, [[0.0, 0.0, -1.0]]])   # and a centre beam
    L = paraboloid_readings(o, u, [0, 0, -35.0], [0, 0, 1.0], 1 / 800, 1 / 800, [1, 0, 0], kn=1 / 800)
    m = measure_normal((o, u), L, sigma=SIGMA, curvature="fit", at=([0, 0, 0], [0, 0, -1.0]))
    assert m.model == "isotropic" and m.curvature.radius_mm == pytest.approx(800.0, rel=1e-6)


def test_curved_exclusion_reports_the_fault_and_the_remaining_beams():
    """Seven beams on a 1 m sphere (radius given), one reading 1 mm long: that beam is excluded,
    the fault reported, dof/threshold those of the six others, and its perpendicular residual is
    its distance from the sphere (independent: |Q - centre| - R)."""
    from drillrivet.calibration.surface import paraboloid_readings

    o, u = _head(7)
    R = 1000.0
    L = paraboloid_readings(o, u, [0, 0, -35.0], [0, 0, 1.0], 1 / R, 1 / R, [1, 0, 0], kn=1 / R)
    L[3] += 1.0
    alpha = 1e-3
    m = measure_normal((o, u), L, sigma=SIGMA, curvature={"radius": R}, alpha=alpha)
    assert m.excluded == ("L4",) and m.fault_detected
    assert m.dof == 6 - 3 and m.threshold == pytest.approx(chi2.ppf(1 - alpha, 3), rel=1e-12)
    centre = np.array([0.0, 0.0, -35.0 - R])
    Q = o[3] + L[3] * u[3]
    # sign: along the normal (+z, toward the beams): the long reading is below the surface,
    # nearer the centre
    assert m.residuals[3] == pytest.approx(np.linalg.norm(Q - centre) - R, rel=1e-5)
    assert m.residuals[3] < -0.99


@pytest.mark.parametrize("sigma", ["abc", object()])
def test_non_numeric_sigma_is_a_measurement_error(sigma):
    o, u = _head(5)
    with pytest.raises(MeasurementError, match="sigma: expected a number"):
        measure_normal((o, u), np.full(5, 35.0), sigma=sigma)


def test_fit_with_seven_beams_is_the_full_curvature():
    """curvature='fit' fits k1, k2 and d1 from 7 beams (6 around, one centre), isotropic below."""
    from drillrivet.calibration.surface import paraboloid_readings

    o, u = _head(6)
    o, u = np.vstack([o, [[0.0, 0.0, 0.0]]]), np.vstack([u, [[0.0, 0.0, -1.0]]])
    L = paraboloid_readings(o, u, [0, 0, -35.0], [0, 0, 1.0], 1 / 500, 1 / 900, [1, 0, 0])
    m = measure_normal((o, u), L, sigma=SIGMA, curvature="fit", at=([0, 0, 0], [0, 0, -1.0]))
    assert m.model == "full"
    assert (m.curvature.k1, m.curvature.k2) == pytest.approx((1 / 500, 1 / 900), rel=1e-6)


def _slanted_head(tilts_deg, radius=40.0):
    """Beams on a circle about z at different slants toward the axis: unequal perpendicular
    variances (n . u_i)^2 sigma^2 on a horizontal skin."""
    n = len(tilts_deg)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    s = np.sin(np.radians(tilts_deg))
    o = np.c_[radius * np.cos(t), radius * np.sin(t), np.zeros(n)]
    u = np.c_[-s * np.cos(t), -s * np.sin(t), -np.cos(np.radians(tilts_deg))]
    return o, u


def _weighted_height_chi2(Q, u, sigma):
    """Independent statistic with unequal variances: weighted least squares of the spot
    heights on (1, x, y) with weights 1 / (u_z sigma)^2 (a horizontal skin: a reading error
    dL moves the spot by u_z dL across it); the chi-square is the weighted residual sum."""
    w = 1.0 / (u[:, 2] * sigma) ** 2
    A = np.c_[np.ones(len(Q)), Q[:, 0], Q[:, 1]]
    W = np.diag(w)
    coef = np.linalg.solve(A.T @ W @ A, A.T @ W @ Q[:, 2])
    e = Q[:, 2] - A @ coef
    return float(e @ W @ e)


@pytest.mark.parametrize("tilts", [(0.0, 35.0, 10.0, 50.0, 20.0), (5.0, 45.0, 25.0, 60.0)])
def test_fault_statistic_with_unequal_variances_equals_weighted_least_squares(tilts):
    """Beams at unequal slants: the statistic is the generalised (weighted) least-squares
    chi-square, not the unweighted one (mutants of the residual projector R = I - H agree with
    the truth only when every variance is the same)."""
    o, u = _slanted_head(tilts)
    n = len(tilts)
    rng = np.random.default_rng(11)
    L = 35.0 / np.cos(np.radians(tilts)) + rng.normal(0, SIGMA, n)
    if n == 4:
        L[1] += 0.08
        with pytest.raises(FaultyReadingError) as e:
            measure_normal((o, u), L, sigma=SIGMA)
        T = e.value.statistic
    else:
        T = measure_normal((o, u), L, sigma=SIGMA).statistic
    Q = o + L[:, None] * u
    assert T == pytest.approx(_weighted_height_chi2(Q, u, SIGMA), rel=1e-3)
    unweighted = _height_chi2(o, -Q[:, 2], SIGMA)
    assert abs(T - unweighted) > 0.05 * T                  # the weights matter here


def test_fault_on_five_beams_that_two_exclusions_explain_cannot_be_isolated():
    """Spots 1-3 on one line: with beam 5 left out, the other four fit any height of spot 4
    exactly, so a fault on beam 4 is explained by excluding beam 4 or beam 5. The message
    names both candidates (not the several-faults message)."""
    o = np.array([[-40.0, 0, 0], [0, 0, 0], [40, 0, 0], [10, 40, 0], [-10, -40, 0]])
    u = np.tile([0.0, 0.0, -1.0], (5, 1))
    L = np.full(5, 35.0)
    L[3] += 0.5
    with pytest.raises(FaultyReadingError,
                       match=r"cannot be isolated \(excluding any of L4, L5 gives") as e:
        measure_normal((o, u), L, sigma=SIGMA)
    assert e.value.statistic == pytest.approx(_height_chi2(o, L, SIGMA), rel=1e-6)


def _sphere_readings(o, u, R, top=-35.0):
    """Readings of vertical beams on a sphere of radius R with its top at z = top (exact)."""
    return -top + R - np.sqrt(R * R - o[:, 0] ** 2 - o[:, 1] ** 2)


def test_sphere_hint_only_for_a_radius_of_at_least_twice_the_spot_distance():
    """Six beams at unequal spot distances (up to 50 mm) on a sphere: no single exclusion
    fits a plane; a radius of 120 mm (2.4 x 50) is offered as the explanation, 80 mm (1.6 x)
    is not (a small sphere would absorb any fault)."""
    t = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    r = np.array([50.0, 25.0, 40.0, 30.0, 45.0, 20.0])
    o = np.c_[r * np.cos(t), r * np.sin(t), np.zeros(6)]
    u = np.tile([0.0, 0.0, -1.0], (6, 1))
    at = ([0.0, 0.0, 0.0], [0.0, 0.0, -1.0])
    with pytest.raises(SurfaceModelError, match=r"one isotropic curvature fits them \(radius 120 mm"):
        measure_normal((o, u), _sphere_readings(o, u, 120.0), sigma=SIGMA, at=at)
    with pytest.raises(FaultyReadingError, match="more than one reading is faulty") as e:
        measure_normal((o, u), _sphere_readings(o, u, 80.0), sigma=SIGMA, at=at)
    assert not isinstance(e.value, SurfaceModelError)


def test_to_dict_reports_the_measured_point():
    o, u = _head(5)
    L = 35.0 + 0.02 * o[:, 0] / 40.0
    a0, a = np.array([3.0, -2.0, 0.0]), np.array([0.2, -0.1, -1.0])
    m = measure_normal((o, u), L, sigma=SIGMA, at=(a0, a))
    t = (m.d - m.normal @ a0) / (m.normal @ a)
    assert np.allclose(m.to_dict()["point_mm"], a0 + t * a, atol=1e-9)
    import dataclasses
    assert dataclasses.replace(m, point=None).to_dict()["point_mm"] is None


def test_bare_pair_directions_of_any_length_are_directions():
    o, u = _head(5)
    L = 35.0 + 0.02 * o[:, 0] / 40.0
    a = measure_normal((o, u), L, sigma=SIGMA)
    b = measure_normal((o, 2.5 * u), L, sigma=SIGMA)
    np.testing.assert_allclose(b.points, o + L[:, None] * u, atol=1e-12)
    assert b.normal == pytest.approx(a.normal, abs=1e-12)


@pytest.mark.parametrize("at", [([0.0, 0.0], [0, 0, -1.0]), ([0, 0, 0.0], [0, -1.0]),
                                ([0, np.nan, 0], [0, 0, -1.0]), ([0, 0, 0.0], [0, np.inf, -1.0])])
def test_at_line_of_wrong_shape_or_not_finite_is_refused(at):
    o, u = _head(5)
    with pytest.raises(MeasurementError, match="at: expected"):
        measure_normal((o, u), np.full(5, 35.0), sigma=SIGMA, at=at)


def test_at_direction_of_any_length_is_a_direction():
    """A short direction vector at 60 degrees from the normal: the same point (the intersection
    of the line with the plane), not a line 'parallel to the plane'."""
    o, u = _head(5)
    L = np.full(5, 35.0)
    a0, a = np.array([2.0, 1.0, 0.0]), np.array([np.sin(np.pi / 3), 0.0, -np.cos(np.pi / 3)])
    m = measure_normal((o, u), L, sigma=SIGMA, at=(a0, 1e-4 * a))
    assert m.point == pytest.approx(a0 + 70.0 * a, abs=1e-9)    # 35 mm down at cos 60 = 0.5


def test_noise_and_readings_at_the_limit():
    """sigma must be below MAX_READING_MM (from the CLI or the rig); a reading of exactly
    MAX_READING_MM is not beyond it; one reading beyond it is named."""
    import dataclasses

    from drillrivet.calibration.normal import MAX_READING_MM
    from drillrivet.models.rig import load_rig

    o, u = _head(5)
    with pytest.raises(MeasurementError, match="sigma: .* below 1e\\+06"):
        measure_normal((o, u), np.full(5, 35.0), sigma=MAX_READING_MM)
    rig = dataclasses.replace(load_rig(), reading_sigma=MAX_READING_MM)
    with pytest.raises(MeasurementError, match="reading_sigma .* below"):
        measure_normal(rig, np.full(4, 34.0))
    assert MAX_READING_MM == 1e6                      # a kilometre
    L = np.full(5, 35.0)
    L[2] = 1e6
    m = measure_normal((o, u), L, sigma=SIGMA, check=False)
    assert m.points[2] == pytest.approx(o[2] + 1e6 * u[2])
    L[2] = 1e6 + 0.5
    with pytest.raises(MeasurementError, match="reading of beam 'L3' is 1e\\+06 mm: beyond"):
        measure_normal((o, u), L, sigma=SIGMA)
    L[2] = 35.0
    L[1] = 0.5                                         # half a millimetre is a reading
    assert measure_normal((o, u), L, sigma=SIGMA, check=False).points[1] == pytest.approx(o[1] + 0.5 * u[1])


def test_sphere_hint_uses_the_spot_distances_from_an_offset_tool_axis():
    """The tool axis off the head frame's origin: the spots' distances are measured from it
    (here the ring about the axis, up to 50 mm): radius 120 mm (2.4 x) is offered, 90 (1.8 x)
    is not."""
    t = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    r = np.array([50.0, 25.0, 40.0, 30.0, 45.0, 20.0])
    c = np.array([30.0, -20.0, 0.0])
    o = c + np.c_[r * np.cos(t), r * np.sin(t), np.zeros(6)]
    u = np.tile([0.0, 0.0, -1.0], (6, 1))
    at = (c, [0.0, 0.0, -1.0])
    with pytest.raises(SurfaceModelError, match=r"one isotropic curvature fits them \(radius 120 mm"):
        measure_normal((o, u), _sphere_readings(o - c, u, 120.0), sigma=SIGMA, at=at)
    with pytest.raises(FaultyReadingError, match="more than one reading is faulty") as e:
        measure_normal((o, u), _sphere_readings(o - c, u, 90.0), sigma=SIGMA, at=at)
    assert not isinstance(e.value, SurfaceModelError)


def test_sphere_hint_with_five_beams():
    """Five beams (the isotropic fit has one redundant reading): the sphere is still named."""
    t = np.linspace(0, 2 * np.pi, 5, endpoint=False)
    r = np.array([50.0, 25.0, 40.0, 30.0, 45.0])
    o = np.c_[r * np.cos(t), r * np.sin(t), np.zeros(5)]
    u = np.tile([0.0, 0.0, -1.0], (5, 1))
    with pytest.raises(SurfaceModelError, match=r"one isotropic curvature fits them \(radius 150 mm"):
        measure_normal((o, u), _sphere_readings(o, u, 150.0), sigma=SIGMA,
                       at=([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]))


def test_sphere_hint_skipped_when_the_isotropic_fit_fails(monkeypatch):
    """If the isotropic fit itself fails (singular or missing beams), the fault is reported as
    such, not as the fit's error."""
    import drillrivet.calibration.normal_fit as normal_fit

    def failing(*args, **kw):
        raise MeasurementError("the beams do not determine the surface model")

    monkeypatch.setattr(normal_fit, "fit_paraboloid", failing)
    o, u = _head(6)
    L = np.full(6, 35.0)
    L[0] += 1.0
    L[3] += 0.7
    with pytest.raises(FaultyReadingError, match="more than one reading is faulty"):
        measure_normal((o, u), L, sigma=SIGMA)


def test_curved_model_on_collinear_spots_is_a_measurement_error():
    """Spots on one line determine no plane to start from and no surface: the curved fit
    says so (a MeasurementError), as for any badly placed beams."""
    o = np.c_[np.linspace(-40, 40, 5), np.zeros(5), np.zeros(5)]
    u = np.tile([0.0, 0.0, -1.0], (5, 1))
    with pytest.raises(MeasurementError, match="do not determine the surface model"):
        measure_normal((o, u), np.full(5, 35.0), sigma=SIGMA, curvature={"radius": 1000.0},
                       at=([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]))


def _curved_head():
    """Five beams at unequal spot distances (spots 1-3 on a line through the axis) and their
    readings on a 1 m sphere touching the origin with the normal +z."""
    o = np.array([[-40.0, 0, 40], [-10, 0, 40], [40, 0, 40], [10, 40, 40], [-15, -35, 40]])
    u = np.tile([0.0, 0.0, -1.0], (5, 1))
    return o, u, _sphere_readings(o, u, 1000.0, top=0.0) + 40.0


def test_curved_fault_messages_count_the_parameters_and_name_the_candidates():
    """Radius given (3 parameters) on 5 beams, a fault on beam 4: excluding beam 4 or beam 5
    explains it (spots 1-3 are collinear); radius fitted (4 parameters): with 5 beams one
    redundant reading, not isolable; two faults: no exclusion explains them."""
    o, u, L0 = _curved_head()
    at = ([0.0, 0.0, 0.0], [0.0, 0.0, -1.0])
    L = L0.copy()
    L[3] += 0.5
    with pytest.raises(FaultyReadingError,
                       match=r"cannot be isolated \(excluding any of L4, L5 gives a consistent fit\)"):
        measure_normal((o, u), L, sigma=SIGMA, curvature={"radius": 1000.0}, at=at)
    with pytest.raises(FaultyReadingError, match="with 5 beams and 4 model parameters the faulty one"):
        measure_normal((o, u), L, sigma=SIGMA, curvature="isotropic", at=at)
    L[0] -= 0.8
    with pytest.raises(FaultyReadingError, match="more than one reading is faulty, or the curvature is wrong"):
        measure_normal((o, u), L, sigma=SIGMA, curvature={"radius": 1000.0}, at=at)


def test_curved_uncertainty_is_the_gauss_markov_covariance_with_the_calibration():
    """Radius given: uncertainty_deg is sqrt(trace) of the normal's (J^T W J)^-1, J the
    finite-difference Jacobian of the ray-sphere readings in (t, alpha, beta), W the inverse
    reading variances (reading noise, plus each beam's calibration covariance mapped onto its
    reading)."""

    from test_surface_edges import _fd_jacobian, _sphere_L, _tangent, _unit

    from drillrivet.models.rig import rig_from_arrays

    o, u = _head(6)
    o = o + [[0.0, 0.0, 40.0]]
    u = np.array([_unit(ui + 0.1 * oi / 40.0 * [1, 1, 0]) for ui, oi in zip(u, o)])
    R, n0 = 800.0, np.array([0.0, 0.0, 1.0])
    at = (np.zeros(3), np.array([0.0, 0.0, -1.0]))
    L = _sphere_L(o, u, np.zeros(3), n0, 1 / R)
    b0, b1 = _tangent(n0)

    def readings(th, oo=o, uu=u):
        return _sphere_L(oo, uu, th[0] * at[1], _unit(n0 + th[1] * b0 + th[2] * b1), 1 / R)
    J = _fd_jacobian(readings, np.zeros(3), [1e-4, 1e-6, 1e-6])
    B = np.array([b0, b1])

    def unc(v):
        C = np.linalg.inv(J.T @ (J / v[:, None]))
        return np.degrees(np.sqrt(np.trace(B.T @ C[1:3, 1:3] @ B)))
    m = measure_normal((o, u), L, sigma=SIGMA, curvature={"radius": R}, at=at)
    assert m.uncertainty_deg == pytest.approx(unc(np.full(6, SIGMA ** 2)), rel=1e-4)
    rng = np.random.default_rng(8)
    bases = np.array([_tangent(ui) for ui in u])
    cov = np.array([np.diag((np.array([0.02, 0.02, 0.02, 3e-4, 3e-4]) * rng.uniform(0.5, 2, 5)) ** 2)
                    for _ in range(6)])
    rig = rig_from_arrays(o, u, reading_sigma=SIGMA)
    rig = rig.with_covariances(cov, bases)
    v = np.empty(6)
    for i in range(6):
        j = _fd_jacobian(lambda d, i=i: _sphere_L((o[i] + d[:3])[None], _unit(u[i] + d[3:] @ bases[i])[None],
                                                   np.zeros(3), n0, 1 / R), np.zeros(5), [1e-4] * 3 + [1e-7] * 2)[0]
        v[i] = SIGMA ** 2 + j @ cov[i] @ j
    mc = measure_normal(rig, L, curvature={"radius": R}, at=at)
    assert mc.uncertainty_deg == pytest.approx(unc(v), rel=1e-3)
    assert mc.uncertainty_deg > 1.1 * m.uncertainty_deg


def test_plane_uncertainty_is_the_first_order_propagation_with_the_calibration():
    """uncertainty_deg of the plane model: sqrt(trace) of the normal's first-order covariance,
    propagated here by finite differences of an SVD plane fit (written in the test) through the
    readings (sigma) and each beam's origin and direction about its basis (its covariance);
    with a beam excluded, the remaining beams' covariances only."""

    from test_surface_edges import _tangent

    from drillrivet.models.rig import rig_from_arrays

    o, u = _slanted_head((0.0, 35.0, 10.0, 50.0, 20.0, 30.0))
    n = len(o)
    rng = np.random.default_rng(12)
    L = 35.0 / np.cos(np.radians([0.0, 35.0, 10.0, 50.0, 20.0, 30.0]))
    bases = np.array([_tangent(ui) for ui in u])
    cov = np.array([np.diag((np.array([0.02, 0.02, 0.02, 3e-4, 3e-4]) * rng.uniform(0.5, 2, 5)) ** 2)
                    for _ in range(n)])

    def normal_of(oo, uu, LL):
        Q = oo + LL[:, None] * uu
        v = np.linalg.svd(Q - Q.mean(axis=0))[2][2]
        return v if v[2] > 0 else -v

    def unc(keep, with_cal):
        C = np.zeros((3, 3))
        for i in np.flatnonzero(keep):
            def f(d, i=i):
                oo, uu, LL = o[keep].copy(), u[keep].copy(), L[keep].copy()
                k = int(np.sum(keep[:i]))
                oo[k] += d[:3]
                uu[k] = uu[k] + d[3:5] @ bases[i]
                LL[k] += d[5]
                return normal_of(oo, uu, LL)
            G = np.array([(f(h) - f(-h)) / (2e-6) for h in np.eye(6) * 1e-6]).T
            Ci = np.zeros((6, 6))
            Ci[5, 5] = SIGMA ** 2
            if with_cal:
                Ci[:5, :5] = cov[i]
            C += G @ Ci @ G.T
        return np.degrees(np.sqrt(np.trace(C)))
    rig = rig_from_arrays(o, u, reading_sigma=SIGMA)
    rig = rig.with_covariances(cov, bases)
    everyone = np.ones(n, bool)
    assert measure_normal((o, u), L, sigma=SIGMA).uncertainty_deg == pytest.approx(unc(everyone, False), rel=1e-5)
    assert measure_normal(rig, L).uncertainty_deg == pytest.approx(unc(everyone, True), rel=1e-5)
    L[4] += 1.0
    m = measure_normal(rig, L)
    assert m.excluded == ("L5",)
    assert m.uncertainty_deg == pytest.approx(unc(np.arange(n) != 4, True), rel=1e-5)


@pytest.mark.parametrize("distances", [["a"] * 5, [{}] * 5, [10 ** 400] * 5])
def test_distances_that_are_not_numbers_are_refused(distances):
    o, u = _head(5)
    with pytest.raises(MeasurementError, match="distances: expected one number"):
        measure_normal((o, u), distances, sigma=SIGMA)


def test_options_are_keyword_only():
    o, u = _head(5)
    with pytest.raises(TypeError):
        measure_normal((o, u), np.full(5, 35.0), SIGMA)
    m = measure_normal(rig=(o, u), distances=np.full(5, 35.0), sigma=SIGMA)
    assert m.normal == pytest.approx([0.0, 0.0, 1.0], abs=1e-12)


def test_missing_noise_warning_points_at_the_caller():
    o, u = _head(5)
    with pytest.warns(UserWarning, match="reading noise unknown") as w:
        measure_normal((o, u), np.full(5, 35.0))
    assert w[0].filename == __file__


def test_fault_residuals_are_the_perpendicular_distances_from_the_fitted_plane():
    """The residuals the fault error carries (and prints) are those of the least-squares plane
    through the spots (independent: the height residuals of an untilted head), positive toward
    the beams."""
    o, u = _head(4)
    L = np.full(4, 35.0)
    L[1] += 0.3
    with pytest.raises(FaultyReadingError) as e:
        measure_normal((o, u), L, sigma=SIGMA)
    z = -L
    A = np.c_[np.ones(4), o[:, :2]]
    resid = z - A @ np.linalg.lstsq(A, z, rcond=None)[0]
    np.testing.assert_allclose(e.value.residuals, resid, atol=1e-5)       # the plane tilts 0.1 deg
    assert f"L2 {resid[1]:+.4g}" in str(e.value)


def test_tool_line_runs_through_the_tool_tip_and_the_datum_foot():
    """The mounting maps head to tool frame (x_T = R x_H + t): the line's point is the tool tip
    (the tool frame's origin); for seed 001's rig the line meets the datum plane at its foot."""
    from drillrivet.calibration.normal import tool_line
    from drillrivet.models.rig import load_rig

    rig = load_rig()
    p, a = tool_line(rig)
    R, t = np.asarray(rig.mounting.R, float), np.asarray(rig.mounting.t, float)
    assert R @ p + t == pytest.approx(np.zeros(3), abs=1e-9)
    n, d = rig.datum_plane[:3], rig.datum_plane[3]
    x = p + (d - n @ p) / (n @ a) * a                  # where the line meets the datum plane
    assert x == pytest.approx(d * n, abs=1e-6)
    assert tool_line((np.zeros((3, 3)), np.eye(3))) is None


def test_a_curved_exclusion_whose_fit_fails_is_skipped(monkeypatch):
    """Leaving out a beam can leave a set the surface fit cannot handle (it raises): that
    candidate is skipped and the others are still tried."""
    import drillrivet.calibration.normal_fit as normal_fit

    o, u, _ = _curved_head()
    o[1, 1] += 15.0                                      # spots 1-3 no longer on one line
    L = _sphere_readings(o, u, 1000.0, top=0.0) + 40.0
    L[3] += 0.5
    real = normal_fit.fit_paraboloid

    def fit(origins, *args, **kw):
        if len(origins) == 4 and not np.any(np.all(origins == o[0], axis=1)):
            raise MeasurementError("the surface model is singular at the readings")
        return real(origins, *args, **kw)
    monkeypatch.setattr(normal_fit, "fit_paraboloid", fit)
    m = measure_normal((o, u), L, sigma=SIGMA, curvature={"radius": 1000.0},
                       at=([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]))
    assert m.excluded == ("L4",)


def test_sphere_hint_on_the_default_line_of_a_converging_head():
    """No tool axis given and none mounted: the line through the mean origin along the mean
    direction (beams converging by 30 degrees: the mean direction is shorter than 1). The
    spots' distances from it decide the hint: a radius 2.04 times the largest is offered."""
    from test_surface_edges import _sphere_L, _unit

    t = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    r = np.array([60.0, 35.0, 50.0, 40.0, 55.0, 30.0])
    o = np.c_[r * np.cos(t), r * np.sin(t), np.zeros(6)]
    s = np.sin(np.radians(30.0))
    u = np.c_[-s * np.cos(t), -s * np.sin(t), -np.full(6, np.cos(np.radians(30.0)))]
    a0, a = o.mean(axis=0), _unit(u.mean(axis=0))
    P = a0 + 35.0 * a
    R = 100.0
    for _ in range(20):                                  # R = 2.04 x the largest spot distance
        Q = o + _sphere_L(o, u, P, -a, 1 / R)[:, None] * u
        spot = np.max(np.linalg.norm(np.cross(Q - a0, a), axis=1))
        R = 2.04 * spot
    L = _sphere_L(o, u, P, -a, 1 / R)
    with pytest.raises(SurfaceModelError, match=f"one isotropic curvature fits them \\(radius {R:.6g} mm"):
        measure_normal((o, u), L, sigma=SIGMA)
