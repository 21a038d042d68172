"""The MATLAB-subset evaluator of the COMPleib benchmark (``tests/benchmarks/bench_general.py``): the constructs
COMPleib.m's plant definitions use give the matrices MATLAB would."""

from __future__ import annotations

import numpy as np

from tests.benchmarks.bench_general import _execute


def _run(code: str) -> dict:
    env: dict = {}
    _execute(code, env)
    return env


def test_indexed_assignment_grows_with_zeros() -> None:
    env = _run("A(2,3)=5; A(1,1:2)=[1 2]; B(3)=4; C=zeros(2); C(:,2)=[7;8];")
    np.testing.assert_array_equal(env["A"], [[1, 2, 0], [0, 0, 5]])
    np.testing.assert_array_equal(env["B"], [[0], [0], [4]])
    np.testing.assert_array_equal(env["C"], [[0, 7], [0, 8]])


def test_ranges_loops_and_functions() -> None:
    env = _run("""
      s=(1:4)'; w=s.^2; r=1:2:7;
      A=[0 1; -w(1)^2 -2*w(1)];
      for i=2:3
        A=blkdiag(A, [0 1; -w(i)^2 -2*w(i)]);
      end
      K=full(spdiags([-ones(4,1) 2*ones(4,1) -ones(4,1)], -1:1, 4, 4));
      E=eye(size(A));
    """)
    np.testing.assert_array_equal(env["w"].ravel(), [1, 4, 9, 16])
    np.testing.assert_array_equal(env["r"].ravel(), [1, 3, 5, 7])
    assert env["A"].shape == (6, 6)
    np.testing.assert_array_equal(env["A"][4:, 4:], [[0, 1], [-81, -18]])
    np.testing.assert_array_equal(env["K"], 2 * np.eye(4) - np.eye(4, k=1) - np.eye(4, k=-1))
    np.testing.assert_array_equal(env["E"], np.eye(6))
