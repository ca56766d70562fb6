import csv
import io

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation import PAPER_TABLE_IV, set_metrics, table_iv

CLASSES = ["box", "cylinder"]
Y = ["box"] * 3 + ["cylinder"] * 2


def _report(rows):
    return set_metrics(np.array(rows, dtype=bool), Y, CLASSES)


@pytest.fixture
def table():
    first = _report([[1, 0], [1, 1], [0, 0], [0, 1], [0, 0]])  # 2 + 1 correct, 1 multi
    second = _report([[1, 1], [1, 1], [1, 0], [1, 1], [0, 1]])  # 5 correct, 3 multi
    return table_iv((0.71, 2.1), (first, second))


def test_rows_match_counts(table):
    rows = table.rows()
    assert rows[0] == ["box", "3", "2", "1", "3", "2"]
    assert rows[1] == ["cylinder", "2", "1", "0", "2", "1"]
    assert rows[2] == ["TOTAL", "5", "3", "1", "5", "3"]
    assert rows[3][2] == "60.00" and rows[3][4] == "100.00"
    assert rows[4][3] == "33.33" and rows[4][5] == "60.00"


def test_text_markdown_csv(table):
    text = table.to_text()
    assert "CR (coef 0.71)" in text and "CR (coef 2.1)" in text
    assert "paper: 60.57 % / 88.11 % correct, 65 % / 89 % multi-labelled" in text
    md = table.to_markdown().splitlines()
    assert md[0].startswith("| class | items |") and md[1] == "|---|---|---|---|---|---|"
    assert md[4] == "| TOTAL | 5 | 3 | 1 | 5 | 3 |"
    parsed = list(csv.reader(io.StringIO(table.to_csv())))
    assert parsed[0][0] == "class" and parsed[3] == ["TOTAL", "5", "3", "1", "5", "3"]
    assert len(parsed) == 1 + 2 + 3


def test_paper_numbers():
    assert PAPER_TABLE_IV["correct_pct"] == (60.57, 88.11)
    assert PAPER_TABLE_IV["correct"][0] / PAPER_TABLE_IV["items"] == pytest.approx(0.6057, abs=1e-4)


def test_mismatched_reports_raise():
    a = _report([[1, 0]] * 5)
    b = set_metrics(np.ones((1, 2), bool), ["box"], CLASSES)
    with pytest.raises(InputError, match="same test objects"):
        table_iv((1.0, 2.1), (a, b))
    with pytest.raises(InputError, match="two coefficients and two reports"):
        table_iv((1.0,), (a, a))
