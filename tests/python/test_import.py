import os
import re

import numpy as np

import ararat

SRC = os.path.abspath(os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")))


def test_version_is_the_headers():
    # libararat/include/ararat/core/version.hpp is the one source of the version
    with open(os.path.join(SRC, "libararat", "include", "ararat", "core", "version.hpp")) as f:
        header = re.search(r'kVersion = "([0-9]+\.[0-9]+\.[0-9]+)"', f.read()).group(1)
    assert ararat.__version__ == header
    assert re.fullmatch(r"\d+\.\d+\.\d+", ararat.__version__)


def test_error_classes_follow_the_cpp_hierarchy():
    for cls in (ararat.ParseError, ararat.JobError, ararat.IoError, ararat.GeometryError):
        assert issubclass(cls, ararat.Error) and issubclass(cls, RuntimeError)
        e = cls("bad value", "x.obj", 3)
        assert (str(e), e.file, e.line, e.message) == ("x.obj:3: bad value", "x.obj", 3, "bad value")
    assert str(ararat.IoError("cannot open", "f.toml")) == "f.toml: cannot open"
    assert issubclass(ararat.JobKeyError, ararat.JobError) and issubclass(ararat.JobKeyError, AttributeError)
    assert issubclass(ararat.librat.LibratError, ararat.Error)


def test_stream_is_keyed_and_uniform():
    a = ararat.uniform_stream(1, 2, 3, 4, 20000)
    b = ararat.uniform_stream(1, 2, 3, 4, 20000)
    c = ararat.uniform_stream(1, 2, 3, 5, 20000)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.min() >= 0.0 and a.max() < 1.0
    # mean of 20000 U(0,1): sigma = 1/sqrt(12*20000) ~ 0.002; allow 4 sigma
    assert abs(a.mean() - 0.5) < 4 * (1 / np.sqrt(12 * 20000))


def test_docstring_examples_run():
    import doctest

    import ararat._toml
    import ararat.job
    import ararat.scenes

    for mod in (ararat, ararat.job, ararat._toml, ararat.scenes):
        failed, attempted = doctest.testmod(mod)
        assert failed == 0 and attempted > 0, mod.__name__
