"""The numpydoc Examples of the discrete-time modules run as doctests."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["hinf_lmi.discrete_norm", "hinf_lmi.discrete", "hinf_lmi.reduce", "hinf_lmi.export", "weights.makeweight"]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert res.attempted > 0 and res.failed == 0
