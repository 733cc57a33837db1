"""finite_float / require_finite: the one number check."""

import math

import pytest

from skintrace_infra.numbers import finite_float, require_finite


class Raises:
    def __float__(self):
        raise RuntimeError('no')


@pytest.mark.parametrize('value, expected', [
    (1, 1.0), (2.5, 2.5), (-0.0, 0.0), (10 ** 300, 1e300),
    (math.nan, None), (math.inf, None), (-math.inf, None), (10 ** 400, None),
    (True, None), ('3.0', None), (b'1', None), (None, None), ([1.0], None), (Raises(), None)])
def test_finite_float(value, expected):
    assert finite_float(value) == expected


def test_require_finite_names_the_value():
    assert require_finite('x_w', 3, minimum=0.0) == 3.0
    with pytest.raises(ValueError, match='x_w must be a finite number'):
        require_finite('x_w', math.nan)
    with pytest.raises(ValueError, match='x_w must be >= 0'):
        require_finite('x_w', -1.0, minimum=0.0)
