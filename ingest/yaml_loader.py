"""The one YAML loader of the project: safe, refuses duplicate keys, reads YAML 1.2 floats.

PyYAML implements YAML 1.1, where a float needs a dot and a signed exponent: ``1e-6``,
``1E6``, ``1.5e6`` and ``-.5`` are read as text. Scientists write them so, and YAML 1.2 (the
current version) reads them as numbers, so an implicit resolver adds the YAML 1.2 float forms
that YAML 1.1 lacks:

- an exponent with or without a dot or sign: ``1e-6``, ``1E6``, ``-2.5e+3``, ``1.e5``, ``.5e3``;
- a signed leading dot: ``-.5``, ``+.5`` (``.5`` and ``6.`` were floats already).

Everything else reads as before: a quoted ``"1e-6"`` stays text; ``.inf``, ``-.inf`` and
``.nan`` are the IEEE values; integers stay integers. Digit separators keep PyYAML's rule
(``1_000`` is the integer 1000 and ``1_000.5`` a float, as PyYAML has always read them, though
strict YAML 1.2 would read text), and the new forms take them in the mantissa too
(``1_000e-3``), never in the exponent. YAML 1.1's other readings (``010`` octal, ``1:30``
base 60) are unchanged.

`load_yaml` parses with libyaml when PyYAML has it (`FastYamlLoader`, several times faster on a
large file) and re-reads a refused document with the pure-Python `YamlLoader`, so that an
error message (problem, line and column) is the same with or without libyaml.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

__all__ = ["FastYamlLoader", "YamlLoader", "load_yaml"]

FLOAT_TAG = "tag:yaml.org,2002:float"
YAML12_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+
    |[-+]\.[0-9][0-9_]*)$""",
    re.VERBOSE,
)
"""The YAML 1.2 floats that YAML 1.1 reads as text (exponent forms, signed leading dot)."""
FLOAT_FIRST = list("-+0123456789.")


class YamlLoader(yaml.SafeLoader):
    """SafeLoader (no objects) that reads YAML 1.2 floats and refuses a key given twice in one
    mapping (the last would win silently)."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict:
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node)
        if not isinstance(key, str | int | float):
            continue  # unhashable keys are reported by construct_mapping itself
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key '{key}'", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node)


class FastYamlLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """The same loader on libyaml when present (the scanner and parser in C; the resolvers,
    these included, and the constructors stay in Python)."""


for _loader in (YamlLoader, FastYamlLoader):
    _loader.add_implicit_resolver(FLOAT_TAG, YAML12_FLOAT, FLOAT_FIRST)
    _loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_yaml(text: str) -> Any:
    """The document in ``text``; None for an empty one.

    Raises
    ------
    yaml.YAMLError
        From `YamlLoader` (its problem and mark), whichever loader refused the document first.
    """
    try:
        return yaml.load(text, Loader=FastYamlLoader)  # SafeLoaders: no objects
    except yaml.YAMLError:
        return yaml.load(text, Loader=YamlLoader)  # its messages, with or without libyaml


def describe_yaml_error(error: yaml.YAMLError, what: str = "invalid YAML") -> str:
    """One line for a refused YAML text: ``line N, column M: <what>: <problem>``."""
    mark = getattr(error, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
    problem = " ".join((getattr(error, "problem", None) or str(error)).split())
    return f"{where}{what}: {problem}"
