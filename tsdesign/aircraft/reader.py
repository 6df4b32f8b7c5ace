"""Validated reading of TOML data (aircraft files and their overrides).

A :class:`TableReader` walks a parsed TOML document, records every key it
consumes, and turns each problem into a :class:`ModelDefinitionError` naming
the dotted key, the expectation and the value.  After parsing,
:meth:`TableReader.finish` rejects keys that no parser consumed (typos).
"""

from __future__ import annotations

import functools
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ModelDefinitionError

__all__ = ["TableReader", "apply_overrides", "load_toml", "tree_copy"]


def load_toml(path: Path) -> dict[str, Any]:
    """The parsed document at ``path`` (a fresh copy the caller may change).  The parse is
    kept per file version (path, modification time, size): a landing campaign loads the
    aircraft file once per run with that run's overrides, and parsing it took 3 ms."""
    st = Path(path).stat()
    return tree_copy(_parsed(str(path), st.st_mtime_ns, st.st_size))


def tree_copy(doc: Any) -> Any:
    """A copy of a parsed TOML document: its tables (dicts) and arrays (lists) new, its values
    shared (TOML's values are immutable: strings, numbers, booleans, dates and times).  What
    copy.deepcopy gives for such a document, at a fraction of its cost (no memo)."""
    if isinstance(doc, dict):
        return {k: tree_copy(v) for k, v in doc.items()}
    if isinstance(doc, list):
        return [tree_copy(v) for v in doc]
    return doc


@functools.lru_cache(maxsize=32)
def _parsed(path: str, mtime_ns: int, size: int) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ModelDefinitionError(f"{path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        enc = "UTF-16" if exc.object[:2] in (b"\xff\xfe", b"\xfe\xff") else "binary or another encoding"
        raise ModelDefinitionError(f"{path}: not UTF-8 text ({enc}: byte {exc.object[exc.start]:#04x} at offset "
                                   f"{exc.start}); TOML files are UTF-8") from None
    except IsADirectoryError:
        raise ModelDefinitionError(f"{path}: is a folder, expected a TOML file") from None
    except OSError as exc:
        raise ModelDefinitionError(f"{path}: cannot be read ({exc.strerror or exc})") from None


def apply_overrides(doc: dict[str, Any], overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """Return a copy of ``doc`` with dotted keys replaced (``"mass.mass_kg"``).

    A new leaf may be created inside an existing table (optional fields such as
    ``atmosphere.density_kg_m3``); whether it is allowed is decided by the
    parser, which rejects unknown keys.
    """
    out = tree_copy(doc)
    for dotted, value in (overrides or {}).items():
        if not isinstance(dotted, str) or not dotted:
            raise ModelDefinitionError(f"override keys must be dotted strings, got {dotted!r}")
        parts = dotted.split(".")
        node: Any = out
        for depth, part in enumerate(parts[:-1]):
            if not isinstance(node, dict) or part not in node or not isinstance(node[part], dict):
                where = ".".join(parts[: depth + 1])
                raise ModelDefinitionError(
                    f"override {dotted!r}: there is no table {where!r} in the aircraft file"
                )
            node = node[part]
        node[parts[-1]] = value
    return out


class TableReader:
    """Typed, range-checked access to a (nested) TOML table."""

    def __init__(self, doc: Mapping[str, Any], source: str, prefix: str = ""):
        self._doc = doc
        self._source = source
        self._prefix = prefix
        self._used: set[str] = set()
        self._children: dict[str, TableReader] = {}

    # -- structure -------------------------------------------------------
    @property
    def source(self) -> str:
        return self._source

    @property
    def prefix(self) -> str:
        """The dotted path of this table in its file ("lmi.pole_region.")."""
        return self._prefix

    def _key(self, key: str) -> str:
        return f"{self._prefix}{key}"

    def _fail(self, key: str, message: str) -> ModelDefinitionError:
        return ModelDefinitionError(f"{self._source}: field {self._key(key)!r} {message}")

    def table(self, key: str) -> TableReader:
        if key in self._children:  # a second reader of the same table shares its record
            return self._children[key]
        if key not in self._doc:
            raise self._fail(key, "is missing (expected a table)")
        value = self._doc[key]
        if not isinstance(value, Mapping):
            raise self._fail(key, f"must be a table, got {type(value).__name__}")
        self._used.add(key)
        child = TableReader(value, self._source, self._key(key) + ".")
        self._children[key] = child
        return child

    def tables(self, key: str) -> list[TableReader]:
        """An array of tables (``[[key]]`` or a list of inline tables), one
        reader each, checked by :meth:`finish` like any child table."""
        if f"{key}[0]" in self._children:  # a second reader shares the records
            return [self._children[f"{key}[{i}]"] for i in range(len(self._doc[key]))]
        if key not in self._doc:
            raise self._fail(key, "is missing (expected a list of tables)")
        value = self._doc[key]
        if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
            raise self._fail(key, f"must be a list of tables, got {value!r}")
        self._used.add(key)
        out = []
        for i, v in enumerate(value):
            child = TableReader(v, self._source, f"{self._key(key)}[{i}].")
            self._children[f"{key}[{i}]"] = child
            out.append(child)
        return out

    def has(self, key: str) -> bool:
        return key in self._doc

    def raw(self, key: str) -> Any:
        """The value at ``key`` as parsed (marked as read); for fields whose
        type depends on the value (e.g. ``mu = "auto"`` or a number)."""
        if key not in self._doc:
            raise self._fail(key, "is missing")
        self._used.add(key)
        return self._doc[key]

    def mapping(self, key: str) -> dict[str, Any]:
        """A table taken whole as {name: value} (every entry marked as read),
        for free-form option tables checked by their consumer."""
        child = self.table(key)
        for k in child._doc:
            child._used.add(k)
        return dict(child._doc)

    def keys(self) -> list[str]:
        return list(self._doc.keys())

    def finish(self) -> None:
        """Reject keys no parser consumed (recursively)."""
        unknown = [k for k in self._doc if k not in self._used]
        if unknown:
            raise ModelDefinitionError(
                f"{self._source}: unknown field(s) "
                + ", ".join(repr(self._key(k)) for k in unknown)
                + " (check the spelling and the unit suffix)"
            )
        for child in self._children.values():
            child.finish()

    # -- leaves ------------------------------------------------------------
    def string(self, key: str) -> str:
        if key not in self._doc:
            raise self._fail(key, "is missing (expected a string)")
        value = self._doc[key]
        if not isinstance(value, str):
            raise self._fail(key, f"must be a string, got {value!r}")
        self._used.add(key)
        return value

    def boolean(self, key: str) -> bool:
        if key not in self._doc:
            raise self._fail(key, "is missing (expected true or false)")
        value = self._doc[key]
        if not isinstance(value, bool):
            raise self._fail(key, f"must be true or false, got {value!r}")
        self._used.add(key)
        return value

    def number(
        self,
        key: str,
        *,
        low: float = -math.inf,
        high: float = math.inf,
        low_open: bool = False,
        default: float | None = None,
    ) -> float:
        """A finite real in [low, high] (or (low, high] with ``low_open``)."""
        if key not in self._doc:
            if default is not None:
                return float(default)
            raise self._fail(key, "is missing (expected a number)")
        value = self._doc[key]
        self._used.add(key)
        return self._check_number(key, value, low, high, low_open)

    def optional_number(self, key: str, **kw: Any) -> float | None:
        if key not in self._doc:
            return None
        return self.number(key, **kw)

    def interval(self, key: str, *, low: float = -math.inf, high: float = math.inf) -> tuple[float, float]:
        """A pair [lower, upper] with lower < upper, both within [low, high]."""
        if key not in self._doc:
            raise self._fail(key, "is missing (expected [lower, upper])")
        value = self._doc[key]
        self._used.add(key)
        if not isinstance(value, list) or len(value) != 2:
            raise self._fail(key, f"must be a list [lower, upper], got {value!r}")
        lo = self._check_number(key, value[0], low, high, False)
        hi = self._check_number(key, value[1], low, high, False)
        if not lo < hi:
            raise self._fail(key, f"must have lower < upper, got [{lo}, {hi}]")
        return lo, hi

    def array(self, key: str, *, ndim: int = 1) -> list:
        """A (nested) list of finite numbers with ``ndim`` levels, rectangular."""
        if key not in self._doc:
            raise self._fail(key, f"is missing (expected a {ndim}-D list of numbers)")
        value = self._doc[key]
        self._used.add(key)

        def check(v, depth):
            if depth == 0:
                return self._check_number(key, v, -math.inf, math.inf, False)
            if not isinstance(v, list) or not v:
                raise self._fail(key, f"must be a non-empty {ndim}-D list of numbers, got {v!r}")
            rows = [check(e, depth - 1) for e in v]
            if depth > 1 and len({len(r) for r in rows}) != 1:
                raise self._fail(key, "must be rectangular (rows of equal length)")
            return rows

        return check(value, ndim)

    def strings(self, key: str) -> list[str]:
        """A list of strings."""
        if key not in self._doc:
            raise self._fail(key, "is missing (expected a list of strings)")
        value = self._doc[key]
        self._used.add(key)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self._fail(key, f"must be a list of strings, got {value!r}")
        return list(value)

    def _check_number(self, key: str, value: Any, low: float, high: float, low_open: bool) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self._fail(key, f"must be a number, got {value!r} ({type(value).__name__})")
        value = float(value)
        if not math.isfinite(value):
            raise self._fail(key, f"must be finite, got {value}")
        too_low = value <= low if low_open else value < low
        if too_low or value > high:
            lb = "(" if low_open else "["
            raise self._fail(key, f"must be in {lb}{low:g}, {high:g}], got {value:g}")
        return value
