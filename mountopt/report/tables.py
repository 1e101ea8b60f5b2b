"""One table, three renderings: terminal text, markdown and CSV (units in the header).

Every table the CLI prints is built as a :class:`Table`, so that its CSV (``name [unit]``
headers, the engineer's units of the problem files: mm, N/mm, deg, Hz, %) is the same table.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass

__all__ = ["Table", "cell"]


def cell(value, digits: int = 6) -> str:
    """A value as text: floats to ``digits`` significant digits, nan/None as ``n/a``."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.{digits}g}"
    return str(value)


@dataclass(frozen=True)
class Table:
    """A table with unit-carrying columns.

    Attributes
    ----------
    title : str
    columns : tuple of (str, str)
        ``(name, unit)``; unit ``""`` for a dimensionless or text column.
    rows : tuple of tuple
        Values (numbers, strings, None).
    """

    title: str
    columns: tuple
    rows: tuple

    @classmethod
    def from_records(cls, title: str, records: list, units: dict | None = None) -> "Table":
        """A table from a list of dicts (the JSON rows of a report), one column per key.

        ``units`` maps a key to its unit (e.g. ``{"target_hz": "Hz"}``); a list value is joined
        with ``"; "``.
        """
        units = units or {}
        keys = list(records[0]) if records else []
        rows = tuple(tuple("; ".join(map(str, r[k])) if isinstance(r[k], list) else r[k]
                           for k in keys) for r in records)
        return cls(title, tuple((k, units.get(k, "")) for k in keys), rows)

    def headers(self) -> list:
        """``"name [unit]"`` per column."""
        return [f"{n} [{u}]" if u else n for n, u in self.columns]

    def to_csv(self) -> str:
        """CSV: a header row of ``name [unit]``, then the rows (full precision numbers)."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.headers())
        for row in self.rows:
            writer.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v)
                             for v in row])
        return buffer.getvalue()

    def to_markdown(self, digits: int = 6) -> str:
        """A GitHub-flavoured markdown table with its title as a heading line."""
        lines = [f"**{self.title}**", "", "| " + " | ".join(self.headers()) + " |",
                 "|" + "|".join("---" for _ in self.columns) + "|"]
        lines += ["| " + " | ".join(cell(v, digits) for v in row) + " |" for row in self.rows]
        return "\n".join(lines) + "\n"

    def to_text(self, digits: int = 6) -> str:
        """Aligned columns for the terminal."""
        body = [self.headers()] + [[cell(v, digits) for v in row] for row in self.rows]
        widths = [max(len(r[k]) for r in body) for k in range(len(self.columns))]
        lines = [self.title]
        for j, r in enumerate(body):
            lines.append("  " + "  ".join(v.ljust(w) if k == 0 else v.rjust(w)
                                          for k, (v, w) in enumerate(zip(r, widths))))
            if j == 0:
                lines.append("  " + "  ".join("-" * w for w in widths))
        return "\n".join(lines) + "\n"
