"""The Riccati method's failures name what failed, what SLICOT said and what to do — never an empty reason."""

from __future__ import annotations

import re

import pytest
import slycot
from slycot.exceptions import SlycotArithmeticError

from hinf_lmi import mixsyn
from hinf_lmi.errors import SolverError


@pytest.mark.parametrize("routine", ["sb10fd", "sb10ad"])
def test_slicot_failure_without_a_message_is_still_explained(monkeypatch, paper_problem, routine):
    def failing(*args, **kwargs):
        raise SlycotArithmeticError("", 3)

    monkeypatch.setattr(slycot, routine, failing)
    with pytest.raises(SolverError) as info:
        mixsyn(*paper_problem, method="riccati")
    msg = str(info.value)
    assert routine.upper() in msg and "INFO = 3" in msg and "method='lmi'" in msg
    assert not re.search(r":\s*(;|$)", msg)          # nothing empty after a colon
