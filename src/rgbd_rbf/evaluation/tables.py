"""Table IV of the paper: per class items, correct recognitions and multi-labelled objects.

Two configurations side by side: sigma coefficient 2.1 (the paper's 2nd configuration) and the
coefficient whose correct recognition is nearest the 1st configuration's 60.57 % (its value is
lost in our copy of the paper), found from the sigma sweep. The tables are returned as text,
Markdown and CSV strings; writing them to files is the caller's job.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from typing import Any

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.metrics import SetReport

__all__ = ["PAPER_TABLE_IV", "TableIV", "table_iv"]

#: The paper's Table IV totals (345 test objects, 10 classes).
PAPER_TABLE_IV: dict[str, Any] = {
    "correct_pct": (60.57, 88.11),
    "multi_labelled_pct": (65.0, 89.0),  # share of the correct ones with several labels
    "correct": (209, 304),
    "multi_labelled": (135, 272),
    "items": 345,
}


def _pct(num: int, den: int) -> str:
    return f"{100.0 * num / den:.2f}" if den else "-"


@dataclass(frozen=True)
class TableIV:
    """Two configurations' set metrics, laid out as the paper's Table IV.

    Attributes
    ----------
    coefficients : tuple of float
        The two sigma coefficients (1st configuration, 2nd configuration).
    reports : tuple of SetReport
        Their metrics on the same test objects.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.evaluation.metrics import set_metrics
    >>> a = set_metrics(np.array([[True, False], [False, False]]), ["x", "y"], ["x", "y"])
    >>> b = set_metrics(np.array([[True, True], [True, True]]), ["x", "y"], ["x", "y"])
    >>> t = table_iv((0.5, 2.1), (a, b))
    >>> print(t.to_markdown().splitlines()[2])
    | x | 1 | 1 | 0 | 1 | 1 |
    """

    coefficients: tuple[float, float]
    reports: tuple[SetReport, SetReport]

    def classes(self) -> list[str]:
        """Class names present in either report, in the first report's order.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> a = set_metrics(np.array([[True, False], [False, False]]), ["x", "y"], ["x", "y"])
        >>> b = set_metrics(np.ones((2, 2), dtype=bool), ["x", "y"], ["x", "y"])
        >>> t = table_iv((0.5, 2.1), (a, b))
        >>> print(*t.classes())
        x y
        """
        names = list(self.reports[0].per_class)
        return names + [c for c in self.reports[1].per_class if c not in names]

    def rows(self) -> list[list[str]]:
        """Rows ``class, items, CR1, FP1, CR2, FP2``, then TOTAL and the percentage rows.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> a = set_metrics(np.array([[True, False], [False, False]]), ["x", "y"], ["x", "y"])
        >>> b = set_metrics(np.ones((2, 2), dtype=bool), ["x", "y"], ["x", "y"])
        >>> t = table_iv((0.5, 2.1), (a, b))
        >>> t.rows()[2], t.rows()[3][2]
        (['TOTAL', '2', '1', '0', '2', '2'], '50.00')
        """
        out = []
        for name in self.classes():
            ms = [r.per_class.get(name) for r in self.reports]
            items = next(m.n for m in ms if m is not None)
            cells = [str(items)]
            for m in ms:
                cells += [str(m.correct), str(m.multi_labelled)] if m else ["0", "0"]
            out.append([name, *cells])
        tot = [r.overall for r in self.reports]
        out.append(
            ["TOTAL", str(tot[0].n)] + [str(v) for o in tot for v in (o.correct, o.multi_labelled)]
        )
        out.append(
            ["Correct recognition (%)", ""] + [x for o in tot for x in (_pct(o.correct, o.n), "")]
        )
        out.append(
            ["Multi-labelled (% of correct)", ""]
            + [x for o in tot for x in ("", _pct(o.multi_labelled, o.correct))]
        )
        return out

    def header(self) -> list[str]:
        """Column names, naming each configuration by its sigma coefficient.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> a = set_metrics(np.array([[True, False], [False, False]]), ["x", "y"], ["x", "y"])
        >>> b = set_metrics(np.ones((2, 2), dtype=bool), ["x", "y"], ["x", "y"])
        >>> t = table_iv((0.5, 2.1), (a, b))
        >>> t.header()[2:4]
        ['CR (coef 0.5)', 'FP (coef 0.5)']
        """
        c1, c2 = (f"{c:.3g}" for c in self.coefficients)
        return [
            "class",
            "items",
            f"CR (coef {c1})",
            f"FP (coef {c1})",
            f"CR (coef {c2})",
            f"FP (coef {c2})",
        ]

    def paper_line(self) -> str:
        """One line comparing the overall figures with the paper's.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> a = set_metrics(np.array([[True, False], [False, False]]), ["x", "y"], ["x", "y"])
        >>> b = set_metrics(np.ones((2, 2), dtype=bool), ["x", "y"], ["x", "y"])
        >>> t = table_iv((0.5, 2.1), (a, b))
        >>> print(t.paper_line().split(";")[0])
        measured: 50.00 % / 100.00 % correct, 0.00 % / 100.00 % multi-labelled
        """
        tot = [r.overall for r in self.reports]
        p = PAPER_TABLE_IV
        return (
            f"measured: {_pct(tot[0].correct, tot[0].n)} % / {_pct(tot[1].correct, tot[1].n)} % "
            f"correct, {_pct(tot[0].multi_labelled, tot[0].correct)} % / "
            f"{_pct(tot[1].multi_labelled, tot[1].correct)} % multi-labelled; paper: "
            f"{p['correct_pct'][0]} % / {p['correct_pct'][1]} % correct, "
            f"{p['multi_labelled_pct'][0]:.0f} % / {p['multi_labelled_pct'][1]:.0f} % "
            "multi-labelled"
        )

    def to_text(self) -> str:
        """Return the table as aligned plain text, with the paper's figures below it.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> a = set_metrics(np.array([[True, False], [False, False]]), ["x", "y"], ["x", "y"])
        >>> b = set_metrics(np.ones((2, 2), dtype=bool), ["x", "y"], ["x", "y"])
        >>> t = table_iv((0.5, 2.1), (a, b))
        >>> lines = t.to_text().splitlines()
        >>> lines[1] == "-" * len(lines[0]), lines[4].split()
        (True, ['TOTAL', '2', '1', '0', '2', '2'])
        """
        table = [self.header(), *self.rows()]
        widths = [max(len(r[i]) for r in table) for i in range(len(table[0]))]
        lines = [
            "  ".join(
                c.ljust(w) if i == 0 else c.rjust(w)
                for i, (c, w) in enumerate(zip(row, widths, strict=True))
            )
            for row in table
        ]
        lines.insert(1, "-" * len(lines[0]))
        return "\n".join([*lines, "", self.paper_line()]) + "\n"

    def to_markdown(self) -> str:
        """Return the table as GitHub Markdown, with the paper's figures below it.

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> a = set_metrics(np.array([[True, False], [False, False]]), ["x", "y"], ["x", "y"])
        >>> b = set_metrics(np.ones((2, 2), dtype=bool), ["x", "y"], ["x", "y"])
        >>> t = table_iv((0.5, 2.1), (a, b))
        >>> print(t.to_markdown().splitlines()[4])
        | TOTAL | 2 | 1 | 0 | 2 | 2 |
        """
        lines = ["| " + " | ".join(self.header()) + " |", "|" + "---|" * 6]
        lines += ["| " + " | ".join(row) + " |" for row in self.rows()]
        return "\n".join([*lines, "", self.paper_line()]) + "\n"

    def to_csv(self) -> str:
        """Return the table as CSV (same rows as :meth:`rows`, no paper line).

        Examples
        --------
        >>> import numpy as np
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> a = set_metrics(np.array([[True, False], [False, False]]), ["x", "y"], ["x", "y"])
        >>> b = set_metrics(np.ones((2, 2), dtype=bool), ["x", "y"], ["x", "y"])
        >>> t = table_iv((0.5, 2.1), (a, b))
        >>> print(t.to_csv().splitlines()[3])
        TOTAL,2,1,0,2,2
        """
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(self.header())
        writer.writerows(self.rows())
        return buf.getvalue()


def table_iv(coefficients: tuple[float, float], reports: tuple[SetReport, SetReport]) -> TableIV:
    """Build Table IV from two configurations' reports on the same test objects.

    Parameters
    ----------
    coefficients : (float, float)
        Sigma coefficients of the 1st and 2nd configuration (e.g. the one nearest 60.57 %
        from :meth:`SweepResult.nearest_coverage`, and 2.1).
    reports : (SetReport, SetReport)
        Their metrics, from :func:`set_metrics`.

    Raises
    ------
    InputError
        If there are not exactly two of each, or the reports count different objects.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.evaluation.metrics import set_metrics
    >>> r = set_metrics(np.array([[True]]), ["x"], ["x"])
    >>> table_iv((1.0, 2.1), (r, r)).rows()[1]
    ['TOTAL', '1', '1', '0', '1', '0']
    """
    if len(coefficients) != 2 or len(reports) != 2:
        raise InputError(
            f"Table IV needs two coefficients and two reports; got {len(coefficients)} and "
            f"{len(reports)}"
        )
    if reports[0].overall.n != reports[1].overall.n:
        raise InputError(
            f"Table IV compares the same test objects; the reports count "
            f"{reports[0].overall.n} and {reports[1].overall.n}"
        )
    return TableIV((float(coefficients[0]), float(coefficients[1])), (reports[0], reports[1]))
