"""Rig description: the embedded seed-001 rig against the printed Table 1, validation, round trips."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from drillrivet.foundation.errors import DescriptionError, InputFileError, OutputFileError
from drillrivet.models.rig import load_rig, rig_from_arrays, rig_from_dict

# Seed 001, Table 1 and Sect. 3, as printed
TABLE1_ORIGINS = [[40.45, 47.89, -9.61], [-41.36, 46.39, 54.13],
                  [42.38, -45.26, 47.42], [-46.34, -49.24, 117.88]]
TABLE1_MNQ = [[0.582, 0.463, 0.669]] * 2 + [[0.589, 0.459, 0.665], [0.582, 0.463, 0.669]]
DATUM = [0.545, 0.446, 0.710, 2.645]


def test_seed_rig_matches_table1_with_the_direction_sign_flipped():
    rig = load_rig()
    assert rig.names == ("LR1", "LR2", "LR3", "LR4")
    np.testing.assert_array_equal(rig.origins, TABLE1_ORIGINS)
    mnq = np.array(TABLE1_MNQ)
    np.testing.assert_allclose(rig.directions, -mnq / np.linalg.norm(mnq, axis=1)[:, None],
                               atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(rig.directions, axis=1), 1.0, atol=1e-15)
    plane = np.array(DATUM) / np.linalg.norm(DATUM[:3])
    np.testing.assert_allclose(rig.datum_plane, plane, atol=1e-15)
    # directions point from the origins toward the datum plane: n.u < 0 while n.p - d > 0
    assert np.all(rig.directions @ rig.datum_plane[:3] < -0.99)
    assert np.all(rig.origins @ rig.datum_plane[:3] - rig.datum_plane[3] > 30)


def test_seed_rig_shows_the_stated_installation_errors():
    """LR4 is 0.1 mm closer to the datum plane, LR3 is tilted 0.5 deg (to the printed digits)."""
    rig = load_rig()
    dist = rig.origins @ rig.datum_plane[:3] - rig.datum_plane[3]
    # 2-decimal origins: rounding changes n.p by at most 0.005 * (|a|+|b|+|c|) = 0.0085 mm
    assert abs(dist[:3].mean() - dist[3] - 0.1) < 0.0085 + 0.005
    assert np.ptp(dist[:3]) < 2 * 0.0085
    cosang = rig.directions[2] @ rig.directions[0]
    tilt = math.degrees(math.acos(min(1.0, cosang)))
    # 3-digit directions: each component +-0.0005, at most ~0.05 deg of angle
    assert abs(tilt - 0.5) < 0.05


def _spec():
    return {"name": "t", "beams": [
        {"name": "a", "origin": [0, 0, 0], "direction": [0, 0, -1]},
        {"name": "b", "origin": [10, 0, 0], "direction": [0.6, 0, -0.8]}]}


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d.pop("name"), "name"),
    (lambda d: d.pop("beams"), "beams"),
    (lambda d: d.update(beams=[]), "beams"),
    (lambda d: d["beams"][0].pop("origin"), "beams.a.origin"),
    (lambda d: d["beams"][0].update(origin=[0, 0]), "beams.a.origin"),
    (lambda d: d["beams"][0].update(origin=[0, "x", 0]), "beams.a.origin[1]"),
    (lambda d: d["beams"][0].update(origin=[0, float("nan"), 0]), "beams.a.origin[1]"),
    (lambda d: d["beams"][1].update(direction=[0.6, 0, -0.81]), "beams.b.direction"),
    (lambda d: d["beams"][1].update(name="a"), "beams.a"),
    (lambda d: d["beams"][1].update(name=""), "beams[1].name"),
    (lambda d: d["beams"][1].update(colour="red"), "beams[1].colour"),
    (lambda d: d.update(datum_plane=[0, 0, 2, 1]), "datum_plane"),
    (lambda d: d.update(reading_sigma=-1), "reading_sigma"),
    (lambda d: d["beams"][0].update(covariance=np.eye(5).tolist()), "beams.a.covariance"),
])
def test_invalid_descriptions_name_the_field(mutate, field):
    d = _spec()
    mutate(d)
    with pytest.raises(DescriptionError) as e:
        rig_from_dict(d, source="x.yaml")
    assert e.value.field == field
    assert "x.yaml" in str(e.value)


def test_bad_yaml_names_the_line(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text("name: x\nbeams:\n  - {name: a, origin: [0, 0\n")
    with pytest.raises(DescriptionError) as e:
        load_rig(p)
    assert e.value.field.startswith("line ")
    with pytest.raises(DescriptionError):
        load_rig(tmp_path / "missing.yaml")


def test_yaml_round_trip_keeps_every_digit_and_the_covariance_in_degrees(tmp_path):
    rng = np.random.default_rng(0)
    base = load_rig()
    A = rng.normal(size=(5, 5))
    cov_rad = A @ A.T * 1e-4
    from drillrivet.calibration.beams import tangent_basis
    rig = base.with_covariances([cov_rad] * len(base), [tangent_basis(np.array(b.direction)) for b in base.beams])
    out = rig.dump(tmp_path / "c.yaml", header="hello\nworld")
    text = out.read_text()
    assert text.startswith("# hello\n# world\n")
    raw = yaml.safe_load(text)
    # the file holds the tilts in degrees
    assert raw["beams"][0]["covariance"][3][3] == pytest.approx(cov_rad[3, 3] * (180 / math.pi) ** 2,
                                                                 rel=1e-14)
    assert raw["beams"][0]["covariance"][0][3] == pytest.approx(cov_rad[0, 3] * 180 / math.pi,
                                                                 rel=1e-14)
    back = load_rig(out)
    np.testing.assert_array_equal(back.origins, rig.origins)
    np.testing.assert_array_equal(back.directions, rig.directions)
    np.testing.assert_allclose(back.covariances, rig.covariances, rtol=1e-13)
    np.testing.assert_array_equal(back.datum_plane, rig.datum_plane)
    assert back.reading_sigma == rig.reading_sigma
    assert [p.name for p in tmp_path.iterdir()] == ["c.yaml"]      # no temp file left


def test_dump_to_an_unwritable_place_is_a_typed_error(tmp_path):
    with pytest.raises(OutputFileError, match="cannot write .*x.yaml: No such file"):
        load_rig().dump(tmp_path / "no" / "dir" / "x.yaml")
    assert list(tmp_path.iterdir()) == []


def test_rig_from_arrays_normalises_and_names():
    r = rig_from_arrays([[0, 0, 0], [1, 0, 0]], [[0, 0, -2], [0, 0, -1]])
    assert r.names == ("L1", "L2")
    np.testing.assert_array_equal(r.directions, [[0, 0, -1], [0, 0, -1]])
    with pytest.raises(DescriptionError):
        rig_from_arrays([[0, 0, 0]], [[0, 0, 1], [0, 0, 1]])


def test_builtin_file_is_the_package_data():
    import drillrivet.models.rig as m
    assert (Path(m.__file__).parent / "data" / m.DEFAULT_RIG).exists()
