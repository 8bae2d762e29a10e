"""Repetition in model files: one block of entries written once, made for every leg of a robot.

A ``repeat:`` block holds ``for:``, a mapping of equal-length lists (an index and per-leg
values), and entries of the sections it may repeat (coordinates, frames, joints, bodies, loops,
constraints, loads, actuators).  For each position k of the lists, every text of the block (keys
too) has ``{name}`` replaced by the k-th value of ``name``: ``'U{i}'`` becomes ``U1``, ``U2`` …
and ``'rot_z({phi})'`` becomes ``rot_z((pi/3))``.  This is text substitution before parsing, so
the result goes through the same whitelist parser as any other expression: nothing is
evaluated, and a value can only be a number or an expression text.
"""
from __future__ import annotations

import re

SECTIONS = ("coordinates", "frames", "joints", "bodies", "loops", "constraints", "loads", "actuators")
_FIELD = re.compile(r"\{([A-Za-z_]\w*)\}")
_PLAIN = re.compile(r"[A-Za-z_]\w*|[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _text(value) -> str:
    """A value as it is inserted: numbers as written, expressions in parentheses."""
    if isinstance(value, str):
        return value if _PLAIN.fullmatch(value.strip()) else f"({value})"
    return repr(value) if isinstance(value, float) else str(value)


def _values(reader, spec, path) -> list:
    """``[{name: text}, …]``, one mapping per leg, from the block's ``for:``."""
    table = reader.mapping(spec["for"], f"{path}.for")
    if not table:
        raise reader.error(f"{path}.for", "expected at least one list of values (an index)")
    lengths = {}
    for key, values in table.items():
        where = f"{path}.for.{key}"
        if not isinstance(key, str) or not key.isidentifier():
            raise reader.error(where, f"{key!r} must be a name (letters, digits, '_')")
        reader.sequence(values, where)
        bad = [v for v in values if isinstance(v, bool) or not isinstance(v, (int, float, str))]
        if bad:
            raise reader.error(where, f"values must be numbers or expressions, got {bad[0]!r}")
        lengths[key] = len(values)
    if len(set(lengths.values())) != 1:
        raise reader.error(f"{path}.for", "the lists must have one value per repetition each, got lengths "
                           + ", ".join(f"{k}: {n}" for k, n in lengths.items()))
    return [{k: _text(v[j]) for k, v in table.items()} for j in range(next(iter(lengths.values())))]


def _substitute(reader, value, values: dict, path: str):
    """``value`` (text, list or mapping, recursively) with every ``{name}`` replaced."""
    if isinstance(value, str):
        def field(match):
            if match.group(1) not in values:
                raise reader.error(path, f"{{{match.group(1)}}} is not one of the repeat's values "
                                   f"({', '.join(values)})")
            return values[match.group(1)]
        return _FIELD.sub(field, value)
    if isinstance(value, list):
        return [_substitute(reader, v, values, path) for v in value]
    if isinstance(value, dict):
        return {_substitute(reader, k, values, path): _substitute(reader, v, values, path) for k, v in value.items()}
    return value


def expand(reader, data) -> dict:
    """``{section: [(name, key path, spec), …]}`` of every repeated entry, in block, leg and entry
    order; names (of named sections) and specs substituted, key paths those of the block."""
    out = {section: [] for section in SECTIONS}
    for b, block in enumerate(reader.sequence(data.get("repeat", []), "repeat")):
        path = f"repeat[{b}]"
        reader.mapping(block, path, "repeat")
        for values in _values(reader, block, path):
            for section in out:
                if section not in block:
                    continue
                where = f"{path}.{section}"
                if section in ("coordinates", "frames"):
                    items = [(k, f"{where}.{k}", v) for k, v in reader.mapping(block[section], where).items()]
                else:
                    items = [(None, f"{where}[{j}]", v) for j, v in enumerate(reader.sequence(block[section], where))]
                for name, at, spec in items:
                    out[section].append((None if name is None else _substitute(reader, str(name), values, at), at,
                                         _substitute(reader, spec, values, at)))
    return out
