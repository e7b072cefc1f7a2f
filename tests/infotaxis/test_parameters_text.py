"""The text form of EI/IDB individuals: what describe prints, the editor reads back."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from common.evolution._parameters import format_infotaxis_genes, parse_infotaxis_genes

positive = st.floats(min_value=1e-6, max_value=1e6, allow_nan=False, allow_infinity=False)


@given(positive, positive, positive)
def test_format_then_parse_keeps_four_significant_digits(df: float, r: float,
                                                         tau: float) -> None:
    back = parse_infotaxis_genes(format_infotaxis_genes([df, r, tau]))
    assert back == pytest.approx([df, r, tau], rel=5e-4)


def test_order_units_comments_and_lines_are_free() -> None:
    text = "# tuned by hand\nInfotaxis(tau = 300 s,\n  R = 1e2, Df = 0.5 m^2/s)  # chapter 5\n"
    assert parse_infotaxis_genes(text) == [0.5, 100.0, 300.0]


@pytest.mark.parametrize(("text", "message"), [
    ("moveUpwind(d = 0.5)", "expected one line `Infotaxis("),
    ("Infotaxis(Df = 1, R = 2)", "missing parameter(s): tau"),
    ("Infotaxis(Df = 1, R = 2, tau = 0)", "tau = 0.0 must be a positive"),
    ("Infotaxis(Df = 1, R = 2, tau = inf)", "tau = inf must be a positive"),
    ("Infotaxis(Df = 1, R = 2, tau = x)", "tau = 'x' is not a number"),
    ("Infotaxis(Df = 1, R = 2, tau = 3, Df = 4)", "Df is given twice"),
    ("Infotaxis(Df = 1, R = 2, q = 3)", "unknown parameter 'q'; allowed: Df, R, tau"),
    ("Infotaxis(Df 1, R = 2, tau = 3)", "cannot read 'Df 1'"),
])
def test_bad_text_names_the_parameter(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=None) as err:
        parse_infotaxis_genes(text)
    assert message in str(err.value)
