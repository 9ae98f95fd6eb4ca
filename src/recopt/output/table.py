"""Plain-text tables: the one layout of every table the text outputs print."""

from __future__ import annotations

__all__ = ["format_table"]


def format_table(headers, rows, aligns=None) -> str:
    """Plain-text table: ``headers`` (list of str), ``rows`` (list of lists of str)."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(headers)]
    aligns = aligns or ["r"] * len(headers)

    def line(cells):
        return "  ".join(c.rjust(w) if a == "r" else c.ljust(w)
                         for c, w, a in zip(cells, widths, aligns)).rstrip()

    out = [line(headers), line(["-" * w for w in widths])]
    out += [line(r) for r in rows]
    return "\n".join(out)
