"""The numbers of the Markdown docs that the code computes are current (drillrivet.docs.numbers)."""

from drillrivet.docs.numbers import COMPUTED, _MARK, doc_files, stale, update


def test_every_computed_passage_is_current():
    assert not stale(), "run `python -m drillrivet.docs.numbers` to rewrite the computed passages"


def test_every_registered_passage_is_used_somewhere():
    used = {m.group("name") for p in doc_files() for m in _MARK.finditer(p.read_text())}
    assert used == set(COMPUTED)


def test_a_stale_passage_is_rewritten():
    text = "x <!-- computed: seed001-readings-span -->1-2 mm<!-- /computed -->"
    new = update(text)
    assert new != text and new.endswith(" mm<!-- /computed -->") and "10.6-57.6 mm" in new
