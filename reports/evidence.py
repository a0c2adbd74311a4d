"""A claim's evidence dict as a few short bullets and small tables a reader can take in.

The claims ledger (:mod:`validation.claims`) stores each check's evidence as a nested JSON
dict. :func:`readable_evidence` turns one into display blocks for the report:

* a scalar becomes a bullet ``"name: value unit"``, the unit read off the key's suffix
  (``_m`` -> m, ``_s`` -> s, ``_steps`` -> steps, ``_db`` -> dB; :func:`split_unit`);
* a per-setting dict (``{"fair": ..., "paper": ...}``) becomes a table with the settings as
  columns and the settings' values, flattened, as rows;
* a per-destroyed-count dict (``{"10": ..., "100": ...}``), or a dict of such dicts (per
  method), becomes a table with the counts as rows;
* a list of dicts (cases, instances) becomes a table of its fields, one column per item when
  there are few items, else min / median / max over the items;
* a long list of numbers is summarised (count, first, last, range); anything nested deeper is
  left to the raw JSON, which the report keeps beside the readable form.

Blocks are plain dicts (JSON-ready, for the Jinja template): ``{"kind": "bullets", "items":
[str, ...]}`` or ``{"kind": "table", "title": str, "columns": [str, ...], "rows": [[str, ...]],
"note": str | None}``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["SETTING_KEYS", "UNIT_SUFFIXES", "counted", "number_text", "readable_evidence", "raw_evidence", "split_unit",
           "value_text"]

#: Key suffixes that carry a unit, longest first (``_steps`` before ``_s``).
UNIT_SUFFIXES: tuple[tuple[str, str], ...] = (("_steps", "steps"), ("_db", "dB"), ("_m", "m"), ("_s", "s"))
#: Keys of a per-setting dict (:data:`validation.claims.settings.SETTING_PRESETS` and the
#: mechanism names of jc-ratio-98).
SETTING_KEYS = frozenset({"default", "fair", "meta", "paper", "reference-code", "published"})
#: Rows of one table at most; the rest is in the raw JSON (the table says how many).
_MAX_ROWS = 10
#: Items of a list of dicts shown one per column; more are summarised as min / median / max.
_MAX_ITEM_COLUMNS = 3
#: Numbers of a list shown in full; a longer list is summarised.
_MAX_LIST = 6
#: Characters of one table cell at most (the raw JSON keeps the whole value).
_MAX_CELL = 80


def split_unit(key: str) -> tuple[str, str | None]:
    """The display name of an evidence key and its unit, from the key's suffix.

    Examples
    --------
    >>> split_unit("range_as_printed_m")
    ('range as printed', 'm')
    >>> split_unit("mean_steps_to_connect")
    ('mean steps to connect', None)
    >>> split_unit("J_c_G_crmgcm_glob")
    ('J_c_G crmgcm glob', None)
    """
    key = str(key)
    unit = None
    for suffix, name in UNIT_SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            key, unit = key[: -len(suffix)], name
            break
    return _name(key), unit


def _name(key: str) -> str:
    # The paper's symbols keep their underscore (J_s, J_c_G, L_max, C_Q: a capital letter and
    # its subscript); the other underscores become spaces.
    out: list[str] = []
    for part in str(key).split("_"):
        previous = out[-1] if out else ""
        if (len(previous) == 1 and previous.isupper()) or (previous in ("J_s", "J_c") and part == "G"):
            out[-1] = f"{previous}_{part}"
        else:
            out.append(part)
    return " ".join(out)


def value_text(value: Any, unit: str | None = None) -> str:
    """One value as display text: 4 significant digits, yes/no, a summarised list.

    Examples
    --------
    >>> value_text(114.7361172547, "m")
    '114.7 m'
    >>> value_text(True)
    'yes'
    >>> value_text([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], "m")
    '8 values, 1 .. 8 m (first 1, last 8)'
    >>> value_text([]), value_text(None)
    ('none', 'none')
    """
    if value is None or (isinstance(value, (Sequence, Mapping)) and not isinstance(value, str) and not value):
        return "none"  # an empty list or dict reads as a word, not as "[]"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        text = str(int(value))
    elif isinstance(value, (float, np.floating)):
        text = number_text(float(value))
    elif isinstance(value, str):
        return value
    elif isinstance(value, Sequence):
        return _list_text(list(value), unit)
    elif isinstance(value, Mapping):
        return ", ".join(f"{k} {value_text(v)}" for k, v in value.items()) if _flat(value) else "(nested: see the raw JSON)"
    else:
        text = str(value)
    return f"{text} {unit}" if unit else text


def counted(count: int, noun: str) -> str:
    """``count`` and ``noun``, plural unless it is one: the report says "1 destroyed count", never
    "1 destroyed counts".

    Parameters
    ----------
    count : int
        How many.
    noun : str
        The singular, made plural by an "s" (every noun the report counts takes one).

    Returns
    -------
    str

    Examples
    --------
    >>> counted(1, "destroyed count"), counted(3, "instance")
    ('1 destroyed count', '3 instances')
    """
    return f"{count} {noun}" + ("" if count == 1 else "s")


def number_text(value: float) -> str:
    """A number as the report prints it: 4 significant digits, whole numbers from 1,000 to
    999,999 (never ``1.648e+04``, which a narrow cell breaks at its sign), 3 significant digits in
    e-notation beyond.

    Parameters
    ----------
    value : float
        Any float; NaN reads ``"NaN"``.

    Returns
    -------
    str

    Examples
    --------
    >>> number_text(114.7361), number_text(16480.2), number_text(2.5e-05), number_text(3.2e7)
    ('114.7', '16480', '2.5e-05', '3.2e+07')
    """
    if value != value:
        return "NaN"
    if value == 0 or 1e-3 <= abs(value) < 1e3:
        return f"{value:.4g}"
    if 1e3 <= abs(value) < 1e6:
        return f"{value:.0f}"
    return f"{value:.3g}"


def _list_text(values: list[Any], unit: str | None) -> str:
    if all(_scalar(v) for v in values):
        if len(values) <= _MAX_LIST:
            return "[" + ", ".join(value_text(v) for v in values) + "]" + (f" {unit}" if unit else "")
        numbers = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
        if len(numbers) == len(values):
            return (f"{len(values)} values, {number_text(min(numbers))} .. {number_text(max(numbers))}"
                    + (f" {unit}" if unit else "") + f" (first {number_text(numbers[0])}, last {number_text(numbers[-1])})")
        return f"{len(values)} items: " + ", ".join(value_text(v) for v in values[:_MAX_LIST]) + ", ..."
    return f"{len(values)} items (see the raw JSON)"


def _scalar(value: Any) -> bool:
    return value is None or isinstance(value, (bool, int, float, str, np.integer, np.floating))


def _flat(mapping: Mapping[str, Any]) -> bool:
    return all(_scalar(v) for v in mapping.values())


def _is_count(key: Any) -> bool:
    try:
        float(str(key))
    except ValueError:
        return False
    return True


def _per_setting(value: Any) -> bool:
    return isinstance(value, Mapping) and bool(value) and set(map(str, value)) <= SETTING_KEYS


def _per_count(value: Any) -> bool:
    return isinstance(value, Mapping) and bool(value) and all(_is_count(k) for k in value)


def _facts(value: Any) -> bool:
    """Whether ``value`` is a setting's facts (:func:`validation.claims.settings.setting_facts`)."""
    return isinstance(value, Mapping) and "preset" in value and "meta_update" in value


def _cell(text: str) -> str:
    return text if len(text) <= _MAX_CELL else text[: _MAX_CELL - 3].rstrip() + "..."


def _leaves(value: Any, prefix: str = "", *, depth: int = 0) -> dict[str, Any]:
    """The raw leaves of a nested dict by row label: keys joined with ", ", units in brackets."""
    if _facts(value):
        # A setting's facts are its preset's parameters, listed under "Method settings"; the
        # preset's name says which, and the raw JSON keeps every field.
        return {f"{prefix}, preset" if prefix else "preset": value.get("preset")}
    if not isinstance(value, Mapping) or depth >= 3:
        return {prefix: value}
    out: dict[str, Any] = {}
    for key, item in value.items():
        if key == "setting" and isinstance(item, Mapping):
            out[f"{prefix}, preset" if prefix else "preset"] = item.get("preset")
            continue
        name, unit = split_unit(key) if not _is_count(key) else (str(key), None)
        label = (f"{prefix}, {name}" if prefix else name) + (f" [{unit}]" if unit else "")
        out.update(_leaves(item, label, depth=depth + 1))
    return out


def _flatten(value: Any) -> list[tuple[str, str]]:
    """(row label, cell) pairs of :func:`_leaves`, cells as display text."""
    return [(label, _cell(value_text(leaf))) for label, leaf in _leaves(value).items()]


def _table(title: str, columns: list[str], rows: list[list[str]]) -> dict[str, Any]:
    note = None
    if len(rows) > _MAX_ROWS:
        note = f"{counted(len(rows) - _MAX_ROWS, 'more row')} in the raw JSON"
        rows = rows[:_MAX_ROWS]
    return {"kind": "table", "title": title, "columns": columns, "rows": rows, "note": note}


def _setting_table(title: str, value: Mapping[str, Any]) -> dict[str, Any]:
    settings = list(value)
    cells = {setting: dict(_flatten(value[setting])) for setting in settings}
    labels = list(dict.fromkeys(label for setting in settings for label in cells[setting]))
    rows = [[label or "value", *(cells[s].get(label, "\u2013") for s in settings)] for label in labels]
    return _table(title, ["", *map(str, settings)], rows)


def _count_table(title: str, value: Mapping[str, Any], unit: str | None, *, by: Sequence[str] | None = None) -> dict[str, Any]:
    """Counts as rows; one column (the values) or, for a dict of per-count dicts, one per key."""
    if by is None:
        counts = sorted(value, key=lambda k: float(str(k)))
        return _table(title, ["", value_text_header(unit)], [[str(k), value_text(value[k])] for k in counts])
    counts = sorted({k for column in by for k in value[column]}, key=lambda k: float(str(k)))
    rows = [[str(k), *(value_text(value[column].get(k)) if k in value[column] else "\u2013" for column in by)] for k in counts]
    return _table(title + (f" [{unit}]" if unit else ""), ["", *map(str, by)], rows)


def value_text_header(unit: str | None) -> str:
    """The header of a table's value column: its unit in brackets, or "value"."""
    return f"[{unit}]" if unit else "value"


def _cases_table(title: str, items: list[Mapping[str, Any]]) -> dict[str, Any]:
    flat = [dict(_flatten(item)) for item in items]
    labels = list(dict.fromkeys(label for item in flat for label in item))
    if len(items) <= _MAX_ITEM_COLUMNS:
        rows = [[label, *(item.get(label, "\u2013") for item in flat)] for label in labels]
        return _table(f"{title} ({len(items)})", ["", *(str(i + 1) for i in range(len(items)))], rows)
    raw = [_leaves(item) for item in items]
    rows = []
    for label in labels:
        values = [leaves.get(label) for leaves in raw]
        numbers = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
        if numbers and len(numbers) == len(values):
            rows.append([label, *(number_text(v) for v in (min(numbers), float(np.median(numbers)), max(numbers)))])
        else:
            distinct = list(dict.fromkeys(value_text(v) for v in values))
            rows.append([label, distinct[0] if len(distinct) == 1 else f"{len(distinct)} distinct", "", ""])
    return _table(f"{title} ({len(items)}; min, median, max)", ["", "min", "median", "max"], rows)


def readable_evidence(evidence: Any) -> list[dict[str, Any]]:
    """A claim's evidence as display blocks: bullets for scalars, small tables for the rest.

    Parameters
    ----------
    evidence : dict, str or None
        The ``evidence`` of a claim record (:class:`validation.experiments.claims.Record`).

    Returns
    -------
    list of dict
        ``{"kind": "bullets", "items": [...]}`` and ``{"kind": "table", "title", "columns",
        "rows", "note"}`` blocks, in the evidence's key order, consecutive bullets merged.
        Empty for None.

    Examples
    --------
    >>> blocks = readable_evidence({"range_m": 114.736, "settings": {"fair": {"time_s": 0.5}, "paper": {"time_s": 0.1}}})
    >>> blocks[0]
    {'kind': 'bullets', 'items': ['range: 114.7 m']}
    >>> blocks[1]["columns"], blocks[1]["rows"]
    (['', 'fair', 'paper'], [['time [s]', '0.5', '0.1']])
    """
    if evidence is None:
        return []
    if not isinstance(evidence, Mapping):
        return [{"kind": "bullets", "items": [value_text(evidence)]}]
    blocks: list[dict[str, Any]] = []

    def bullet(text: str) -> None:
        if blocks and blocks[-1]["kind"] == "bullets":
            blocks[-1]["items"].append(text)
        else:
            blocks.append({"kind": "bullets", "items": [text]})

    for key, value in evidence.items():
        name, unit = split_unit(key)
        title = name + (f" [{unit}]" if unit else "")
        if _scalar(value) or (isinstance(value, (Sequence, Mapping)) and not value) or (
                isinstance(value, Sequence) and not isinstance(value, str) and all(_scalar(v) for v in value)):
            bullet(f"{name}: {value_text(value, unit)}")
        elif _per_setting(value):
            blocks.append(_setting_table(title, value))
        elif _per_count(value):
            if _flat(value):
                blocks.append(_count_table(name, value, unit))
            else:
                blocks.append(_table(title, ["", "value"], [[label, cell] for label, cell in _flatten(value)]))
        elif isinstance(value, Mapping) and value and all(_per_count(v) and _flat(v) for v in value.values()):
            blocks.append(_count_table(name, value, unit, by=list(value)))
        elif isinstance(value, Mapping) and _flat(value):
            if len(value) <= _MAX_LIST:
                bullet(f"{name}: " + "; ".join(f"{k} {value_text(v, unit)}" for k, v in value.items()))
            else:
                blocks.append(_table(title, ["", "value"], [[str(k), value_text(v)] for k, v in value.items()]))
        elif isinstance(value, Sequence) and not isinstance(value, str) and value and all(isinstance(v, Mapping) for v in value):
            blocks.append(_cases_table(name, list(value)))
        elif isinstance(value, Mapping):
            blocks.append(_table(title, ["", "value"], [[label, cell] for label, cell in _flatten(value)]))
        else:
            bullet(f"{name}: {value_text(value, unit)}")
    return blocks


def raw_evidence(evidence: Any) -> str:
    """The evidence as JSON (keys sorted), for the report's details element and the PDF's
    appendix: a dict's entries one per line, indented; a list of scalars on one line (one number
    per line would make the appendix twenty pages long).

    Examples
    --------
    >>> print(raw_evidence({"b": [1, 2.5], "a": {"x": None}}))
    {
     "a": {
      "x": null
     },
     "b": [1, 2.5]
    }
    """
    return _compact(evidence, 0)


def _compact(value: Any, depth: int) -> str:
    pad, inner = " " * depth, " " * (depth + 1)
    if isinstance(value, Mapping) and value:
        items = [f"{inner}{json.dumps(str(k))}: {_compact(value[k], depth + 1)}" for k in sorted(value, key=str)]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}"
    if isinstance(value, (list, tuple)) and value and not all(_scalar(v) for v in value):
        return "[\n" + ",\n".join(f"{inner}{_compact(v, depth + 1)}" for v in value) + f"\n{pad}]"
    return json.dumps(value, default=str)
