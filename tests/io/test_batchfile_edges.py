"""Issue 25, the batch files' edges (drillrivet/io/batch*.py): each test fails on a mutant that
the batch reader's and writer's other tests let live (``make mutation``;
tests/mutation/equivalents.txt lists the rest)."""

from __future__ import annotations
