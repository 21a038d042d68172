"""Fuzz tests of the two file readers a user feeds: the problem-file reader (JSON) and the sweep configuration
reader (TOML).  Whatever the bytes, the outcome is a result or a typed error of the package, never a traceback."""

from __future__ import annotations

import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experiments.studies.lmi_vs_riccati import problem_from_dict, read_problem_file
from experiments.sweeps.config import load_config
from hinf_lmi.errors import HinfLmiError

#: Examples per fuzz test: enough to reach every branch of a reader, each test well under 20 s.
MAX_EXAMPLES = 200
FUZZ = settings(max_examples=MAX_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

_scalars = st.one_of(st.none(), st.booleans(), st.integers(min_value=-10**400, max_value=10**400),
                     st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))
_json = st.recursive(_scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                        st.dictionaries(st.text(max_size=5), inner, max_size=4)),
                     max_leaves=20)
_coeffs = st.lists(st.one_of(st.floats(-1e3, 1e3), st.integers(-5, 5), _scalars), min_size=0, max_size=4)
_tf = st.one_of(_json, st.fixed_dictionaries({"num": _coeffs, "den": _coeffs}))
_problem = st.fixed_dictionaries({}, optional={"name": _scalars, "G": _tf, "W1": _tf, "W2": _tf, "W3": _tf})


def _read_problems(path) -> None:
    try:
        for i, raw in enumerate(read_problem_file(path)):
            problem_from_dict(raw, default_name=f"problem{i}")
    except HinfLmiError:
        pass


@FUZZ
@given(doc=st.one_of(_problem, st.lists(_problem, max_size=3), _json))
def test_problem_reader_on_any_json(tmp_path, doc):
    f = tmp_path / "p.json"
    f.write_text(json.dumps(doc))  # Python's json writes NaN/Infinity too, which the reader must take or refuse
    _read_problems(f)


@FUZZ
@given(data=st.binary(max_size=200) | st.text(alphabet="[]{}\":,0123456789.eE-truefalsn ", max_size=200)
       .map(str.encode))
def test_problem_reader_on_any_bytes(tmp_path, data):
    f = tmp_path / "p.json"
    f.write_bytes(data)
    _read_problems(f)


_toml_value = st.one_of(
    st.integers(-10**6, 10**6).map(str), st.floats(allow_nan=True, allow_infinity=True).map(
        lambda x: {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(repr(x), repr(x))),
    st.booleans().map(lambda b: "true" if b else "false"), st.text(max_size=6).map(json.dumps),
    st.sampled_from(['"paper"', '"tuned"', '"lmi"', '"riccati"', '"paper_calibrated"', "[]", "[1e9, 2e9]",
                     '["lmi", "riccati"]', '["lmi", "lmi"]', "[[1]]", '[{a = 1}]',
                     "{ start = 1e9, stop = 2e9, num = 2 }",
                     "{ start = 1e-14, stop = 1e-12, num = 3, log = true }", "{ start = 0, stop = 1, num = 10000000 }",
                     "{ W1 = 1 }", "{ W1 = { num = [1], den = [1, 1] }, W2 = 0.1 }", "{ num = 2 }"]))
_keys = st.sampled_from(["bulk_modulus", "leakage", "max_points", "base", "force", "methods", "weights", "backoff",
                         "nominal_method", "nominal_controller", "nonlinear", "step_amplitude", "t_final", "bogus"])
_section = st.tuples(st.sampled_from(["grid", "plant", "design", "evaluate", "other"]),
                     st.dictionaries(_keys, _toml_value, max_size=4))


def _toml(sections) -> str:
    return "\n".join(f"[{name}]\n" + "\n".join(f"{k} = {v}" for k, v in body.items()) for name, body in sections)


@FUZZ
@given(sections=st.lists(_section, max_size=4, unique_by=lambda s: s[0]))
def test_sweep_config_reader_on_structured_toml(tmp_path, sections):
    f = tmp_path / "c.toml"
    f.write_text(_toml(sections))
    try:
        load_config(f)
    except HinfLmiError:
        pass


@FUZZ
@given(data=st.binary(max_size=200))
def test_sweep_config_reader_on_any_bytes(tmp_path, data):
    f = tmp_path / "c.toml"
    f.write_bytes(data)
    try:
        load_config(f)
    except HinfLmiError:
        pass
