"""Seed 000's errata come from the checker's verdicts on the transcription of Sect. 2-3."""

from pathlib import Path

import numpy as np
import pytest

from drillrivet.symbolic import errata

ROOT = Path(__file__).resolve().parents[2]

#: erratum -> (formula id, the diagnosis or verdict the checker must give), in the paper's order:
#: the 12 numeric errata of the hand-made list, the sign of z1 in Eq. (12) (a text erratum before)
#: and the new one: th_zt where the A2 rotation belongs (Eqs. 3, 5, 6, 12)
EXPECTED = {
    "Eqs. (3), (5), (6), (12): a z translation th_zt where the A2 rotation belongs": [
        ("Eq. (3), y", "a missing term: -567*sin(A2)"),
        ("Eq. (3), z", "terms differ: missing 567*cos(A2) + 1271.823; extra A2 + 1838.823")],
    "Eq. (5): the inverse of a product must reverse it": [
        ("Eq. (5) factor order only, P x", "a missing term: Z*sin(B)"),
        ("Eq. (5) factor order only, P z", "terms differ: missing -Z*cos(B); extra -Z")],
    "Eq. (7): only the rotary joints turn the tool axis": [
        ("Eq. (7), O x", "a missing term: -sin(B)*cos(A2)"), ("Eq. (7), O y", "a missing term: -sin(A2)")],
    "Eq. (9), (10): atan2's second argument is v'^T z', not w^T z'": [
        ("Eq. (9), B", "atan2's first argument agrees, the second differs: printed 0"),
        ("Eq. (10), A2", "atan2's first argument agrees, the second differs: printed 0")],
    "Eq. (11): w_A = (1, 0, 0), not (0, 0, 1)": [
        ("Eq. (11), w_A = (0, 0, 1) in Eq. (10)", "undefined at every target")],
    "Eq. (11), (14): B": [
        ("Eq. (14), B", "branch +1: atan2's first argument negated; branch -1: atan2's second argument negated")],
    "Eq. (11), (14): the sign of A2": [
        ("Eq. (14), A2 (+)", "atan2's first argument negated"), ("Eq. (14), A2 (-)", "atan2's first argument negated")],
    "after Eq. (11): the middle row of e^{xi_Bw th_Bw} is (0, 1, 0, 0)": [
        ("e^{xi_Bw th_Bw} as printed, in Eq. (12), P y", "terms differ: missing Y2")],
    "Eq. (12): the bracket's z1 enters with a minus sign": [
        ("Eq. (12), P x", "the sign of the term Z*sin(B) is flipped"),
        ("Eq. (12), P z", "the sign of the term -Z*cos(B) is flipped")],
    "Eq. (14): z1 (cos B, sin B in the target terms)": [
        ("Eq. (14), z1", "terms differ: missing px*sin(B) - pz*cos(B); extra px*sin(A2) - pz*cos(A2)")],
    "Eq. (14): the columns' pairing": [
        ("Eq. (14), z2", "an extra term: 4420*sin(B)"), ("Eq. (14), z4", "a missing term: 4420*sin(B)")],
    "Sect. 3: P_A1 (the x of the upper A axis)": [
        ("Eq. (15), x (printed P_A1)", "a constant offset of -1230.7 mm")],
    "Eq. (15), (16): z (the upper A axis is above the lower one)": [
        ("Eq. (16), z5", "the sign of the term 1045.5*cos(A2) is flipped")],
    "Eq. (16): y1 (y_A2, not y_A1)": [("Eq. (16), y1", "a constant offset of -531.256 mm")],
}
#: printed formulas that are right (Eq. 8 among them), each proved or checked by the checker
HOLD = ["Eq. (3), x", "Eq. (8) -> (10), A2", "Eq. (8) -> (9), B", "Eq. (12), P y", "Eq. (13), x",
        "Eq. (13), y2", "Eq. (13), -z1", "Eq. (14), x", "Eq. (14), y2", "Eq. (14), z3", "Eq. (15), y",
        "Eq. (16), A1"]


@pytest.fixture(scope="module")
def result():
    return errata.seed000_check()


def test_the_verdicts_reproduce_the_errata_list(result):
    assert [e.label for e in errata.errata(result)] == list(EXPECTED)
    by_id = {r.formula.id: r for r in result.results}
    for label, cases in EXPECTED.items():
        for fid, diagnosis in cases:
            r = by_id[fid]
            assert r.verdict == "fails" and r.formula.erratum == label, fid
            assert r.diagnosis.startswith(diagnosis), (fid, r.diagnosis)
    assert sorted(r.formula.id for r in result.results if r.verdict == "holds") == sorted(HOLD)
    assert not [r for r in result.results if r.verdict == "holds on a subset"]


def test_the_numbers_at_the_paper_example(result):
    """Printed formulas at the example against Table 1 (the paper's published values)."""
    from drillrivet.models.machine import load_example

    t1 = {k: v[0] for k, v in load_example().table1.items()}
    ex = {r.formula.id: r.example for r in result.results}
    assert ex["Eq. (16), y1"][0] == pytest.approx(-734.425, abs=1e-3)
    assert ex["Eq. (16), y1"][1] == pytest.approx(t1["Y1"], abs=1e-3)
    assert ex["Eq. (16), z5"][0] == pytest.approx(-2246.739, abs=1e-3)
    assert ex["Eq. (16), z5"][1] == pytest.approx(t1["Z5"], abs=1e-3)
    assert ex["Eq. (14), z1"][0] == pytest.approx(-1124.985, abs=1e-3)
    assert np.degrees(ex["Eq. (14), A2 (+)"][0]) == pytest.approx(-t1["A2"], abs=1e-4)
    # the B step of the columns: l12 sin B between (Z1, Z2) and (Z3, Z4), as Table 1 has it
    assert ex["Eq. (14), z2"][0] - ex["Eq. (14), z2"][1] == pytest.approx(t1["Z3"] - t1["Z1"], abs=2e-3)
    # Eq. (5)'s order moves P by |Z sin B| at the example
    d = ex["Eq. (5) factor order only, P x"]
    assert abs(d[0] - d[1]) == pytest.approx(abs(-239.833 * np.sin(np.radians(0.468842))), abs=1e-3)


def test_errata_document_is_current(result):
    assert (ROOT / "docs" / "errata_seed000.md").read_text() == errata.markdown(result), \
        "run `python -m drillrivet.symbolic.errata --markdown > docs/errata_seed000.md`"
