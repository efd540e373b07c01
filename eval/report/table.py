"""A report table rendered three ways: Markdown (bold best per column), CSV and LaTeX booktabs."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass


@dataclass
class Table:
    """A report table: ``columns`` (header), ``rows`` (list of (label cells, value cells)), value formats and
    which value columns are "best when max" (+1), "best when min" (-1) or not ranked (0)."""

    name: str
    title: str
    label_cols: list[str]
    columns: list[str]
    rows: list[tuple[list[str], list]]
    formats: list[str]
    best: list[int]
    groups: list[tuple[str, int]] | None = None  # (group header, span) over value columns
    row_groups: bool = False  # first label col groups rows (bold best within each group)

    def cell(self, j: int, v) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "-"
        f = self.formats[j]
        if f == "str" or isinstance(v, str):
            return str(v)
        if f == "pct":
            return f"{100 * v:.0f}%"
        if f == "pctd":
            return f"{100 * v:+.0f}%"
        if f == "int":
            return f"{int(v)}"
        return format(v, f)

    def _best_idx(self) -> dict[int, set[int]]:
        """Value column -> set of row indices holding the best value (within row groups if any)."""
        out: dict[int, set[int]] = {}
        groups: dict[str, list[int]] = {}
        for i, (lab, _) in enumerate(self.rows):
            groups.setdefault(lab[0] if self.row_groups else "", []).append(i)
        for j, b in enumerate(self.best):
            if not b:
                continue
            out[j] = set()
            for idx in groups.values():
                vals = [
                    (self.rows[i][1][j], i)
                    for i in idx
                    if self.rows[i][1][j] is not None
                    and not (isinstance(self.rows[i][1][j], float) and math.isnan(self.rows[i][1][j]))
                ]
                if len(vals) < 2:
                    continue
                target = max(v for v, _ in vals) if b > 0 else min(v for v, _ in vals)
                out[j] |= {i for v, i in vals if self.cell(j, v) == self.cell(j, target)}
        return out

    def markdown(self) -> str:
        best = self._best_idx()
        hdr = self.label_cols + (self.columns if not self.groups else self._flat_group_cols())
        lines = [f"**{self.title}**", "", "| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
        for i, (lab, vals) in enumerate(self.rows):
            cells = [f"**{self.cell(j, v)}**" if i in best.get(j, ()) else self.cell(j, v) for j, v in enumerate(vals)]
            lines.append("| " + " | ".join(lab + cells) + " |")
        return "\n".join(lines) + "\n"

    def _flat_group_cols(self) -> list[str]:
        out, j = [], 0
        for g, span in self.groups:
            for c in self.columns[j : j + span]:
                out.append(f"{g} {c}".strip())
            j += span
        return out

    def csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.label_cols + (self.columns if not self.groups else self._flat_group_cols()))
        for lab, vals in self.rows:
            w.writerow(
                lab
                + [
                    ""
                    if v is None or (isinstance(v, float) and math.isnan(v))
                    else (f"{v:.6g}" if isinstance(v, float) else v)
                    for v in vals
                ]
            )
        return buf.getvalue()

    def latex(self) -> str:
        best = self._best_idx()
        esc = lambda s: s.replace("%", r"\%").replace("_", r"\_").replace("|", "/").replace("°", r"\textdegree{}")  # noqa: E731
        spec = "l" * len(self.label_cols) + "c" * len(self.columns)
        out = [
            r"\begin{table}[tbhp]",
            r"\centering",
            rf"\caption{{{esc(self.title)}}}",
            rf"\begin{{tabular}}{{{spec}}}",
            r"\toprule",
        ]
        if self.groups:
            cells, rules, c = [""] * len(self.label_cols), [], len(self.label_cols) + 1
            for g, span in self.groups:
                cells.append(rf"\multicolumn{{{span}}}{{c}}{{{esc(g)}}}")
                rules.append(rf"\cmidrule(lr){{{c}-{c + span - 1}}}")
                c += span
            out.append(" & ".join(cells) + r" \\")
            out.append(" ".join(rules))
        out.append(" & ".join(esc(c) for c in self.label_cols + self.columns) + r" \\")
        out.append(r"\midrule")
        prev = None
        for i, (lab, vals) in enumerate(self.rows):
            if self.row_groups and prev is not None and lab[0] != prev:
                out.append(r"\midrule")
            labs = [esc(lab[0]) if not self.row_groups or lab[0] != prev else ""] + [esc(x) for x in lab[1:]]
            prev = lab[0]
            cells = [
                rf"\textbf{{{esc(self.cell(j, v))}}}" if i in best.get(j, ()) else esc(self.cell(j, v))
                for j, v in enumerate(vals)
            ]
            out.append(" & ".join(labs + cells) + r" \\")
        out += [r"\bottomrule", r"\end{tabular}", rf"\label{{tab:tipcast_{self.name}}}", r"\end{table}"]
        return "\n".join(out) + "\n"
