import re

import numpy as np

import ararat


def test_version_matches_cli_format():
    assert re.fullmatch(r"\d+\.\d+\.\d+", ararat.__version__)


def test_stream_is_keyed_and_uniform():
    a = ararat.uniform_stream(1, 2, 3, 4, 20000)
    b = ararat.uniform_stream(1, 2, 3, 4, 20000)
    c = ararat.uniform_stream(1, 2, 3, 5, 20000)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.min() >= 0.0 and a.max() < 1.0
    # mean of 20000 U(0,1): sigma = 1/sqrt(12*20000) ~ 0.002; allow 4 sigma
    assert abs(a.mean() - 0.5) < 4 * (1 / np.sqrt(12 * 20000))
