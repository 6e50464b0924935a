"""Strict reading of YAML (the YAML half of :mod:`drillrivet.io.strict`, which re-exports
:func:`load_yaml`: read files through that module).

- safe tags only, and only ``true``/``false`` are booleans (not YAML 1.1's ``on``/``off``/
  ``yes``/``no``);
- a mapping must not repeat a key (the last one would silently win): the message names the key
  and the line of its second occurrence;
- aliases may not expand to more than :data:`MAX_YAML_NODES` nodes (a 1 KB "billion laughs"
  file is refused while it is composed, before any value is built);
- ``text_scalars=True`` keeps every scalar as the text written (``533.120`` stays
  ``'533.120'``: the printed digits of a value), under the same rules.

Example
-------
>>> load_yaml("a: 1.50\\nb: on", "m.yaml"), load_yaml("a: 1.50", "m.yaml", text_scalars=True)
({'a': 1.5, 'b': 'on'}, {'a': '1.50'})
>>> try:
...     load_yaml("a: 1\\na: 2", "m.yaml", text_scalars=True)
... except Exception as exc:
...     print(exc)
m.yaml, line 2: duplicate key 'a' (first given at line 1)
"""

from __future__ import annotations

import re
from typing import Any

from drillrivet.foundation.errors import InputFileError

__all__ = ["MAX_YAML_NODES", "DuplicateKeyError", "load_yaml"]

#: the most nodes a YAML document may hold once its aliases are expanded
MAX_YAML_NODES = 100_000


class DuplicateKeyError(ValueError):
    """Internal: a repeated key (converted to InputFileError / DescriptionError by callers)."""

    def __init__(self, key, line: int | None, first_line: int | None = None):
        self.key, self.line, self.first_line = key, line, first_line
        first = f"first given at line {first_line}" if first_line else "each key may appear once"
        super().__init__(f"duplicate key {key!r} ({first})")



def _yaml_loader(text_scalars: bool = False):
    import yaml

    class StrictLoader(yaml.BaseLoader if text_scalars else yaml.SafeLoader):
        """SafeLoader (or, for text scalars, BaseLoader) that refuses a repeated mapping key
        (naming the key and its line) and an alias bomb."""

        def construct_mapping(self, node, deep=False):
            if isinstance(node, yaml.MappingNode):
                if not text_scalars:
                    self.flatten_mapping(node)
                seen = {}
                for key_node, _ in node.value:
                    key = self.construct_object(key_node, deep=deep)
                    try:
                        hashed = key in seen
                    except TypeError:
                        continue
                    if hashed:
                        raise DuplicateKeyError(key, key_node.start_mark.line + 1, seen[key])
                    seen[key] = key_node.start_mark.line + 1
            return super().construct_mapping(node, deep=deep)

        def get_single_node(self):
            node = super().get_single_node()
            if node is not None:
                _check_expansion(node)
            return node

    if text_scalars:
        return StrictLoader
    StrictLoader.add_constructor("tag:yaml.org,2002:map", StrictLoader.construct_yaml_map)
    # YAML 1.1 reads on/off/yes/no as booleans (a key `on:` would be True): only true/false are
    StrictLoader.yaml_implicit_resolvers = {
        k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    StrictLoader.add_implicit_resolver(
        "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
    return StrictLoader


class _AliasBomb(ValueError):
    pass


def _check_expansion(root) -> None:
    """Refuse a composed YAML node graph whose aliases expand to more than MAX_YAML_NODES
    nodes (each distinct node is visited once: the sizes of shared nodes are memoised)."""
    import yaml

    size: dict[int, int] = {}
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if key in size and not done:
            continue
        if isinstance(node, yaml.ScalarNode):
            size[key] = 1
            continue
        children = ([c for pair in node.value for c in pair] if isinstance(node, yaml.MappingNode)
                    else list(node.value))
        if not done:
            size.setdefault(key, 0)           # a recursive alias counts as one node
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in size)
            continue
        total = 1 + sum(size.get(id(c), 1) for c in children)
        if total > MAX_YAML_NODES:
            raise _AliasBomb(f"YAML aliases expand to more than {MAX_YAML_NODES} nodes "
                             f"(line {node.start_mark.line + 1}); write the values out")
        size[key] = total


_LOADERS: dict[bool, type] = {}


def load_yaml(text: str, path: str, *, text_scalars: bool = False) -> Any:
    """Parse YAML strictly (safe tags only, no repeated keys); InputFileError with the line.

    ``text_scalars``: every scalar is the text written (a str), e.g. to read printed digits."""
    import yaml

    if text_scalars not in _LOADERS:
        _LOADERS[text_scalars] = _yaml_loader(text_scalars)
    try:
        return yaml.load(text, Loader=_LOADERS[text_scalars])  # noqa: S506 (Safe/BaseLoader subclass)
    except DuplicateKeyError as exc:
        raise InputFileError(path, str(exc), exc.line, field=str(exc.key)) from None
    except _AliasBomb as exc:
        raise InputFileError(path, str(exc)) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputFileError(path, f"not valid YAML: {problem}", line) from None
    except RecursionError:
        raise InputFileError(path, "not valid YAML: nested too deeply") from None
    except (ValueError, TypeError, OverflowError) as exc:   # e.g. a timestamp out of range
        raise InputFileError(path, f"not valid YAML: {exc}") from None
