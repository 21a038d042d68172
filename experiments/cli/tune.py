"""Sub-command ``hinf-lmi tune``: automatic weight search, :func:`weights.tune.tune`.

``--plant paper`` is the seed paper's Eq. 11; ``--plant physical`` the 4-state linearization of the
physical EHSS model (:meth:`experiments.models.ehss.EHSSParams.alleyne_hedrick` at zero force).  Heavy modules are
imported inside the handler so that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

from experiments.cli.args import statespace_json
from experiments.jsonsafe import json_number, jsonable


def _plant(name: str) -> Any:
    """The plant of ``--plant``: the paper's Eq. 11, or the physical model linearized at zero force."""
    if name == "paper":
        from experiments.models.paper import paper_plant

        return paper_plant()
    from experiments.models.ehss import EHSSParams, linearize

    return linearize(EHSSParams.alleyne_hedrick())


def _search_for(name: str, G: Any):
    """The default search space (its W2 range, 1e-7..1e-5, suits both plants: both need large |K|)."""
    from weights.tune import SearchSpace

    return SearchSpace()


def _tf_json(W: Any) -> dict | None:
    if W is None:
        return None
    return {"num": [float(v) for v in W.num[0][0]], "den": [float(v) for v in W.den[0][0]]}


def _cmd_tune(args: argparse.Namespace) -> int:
    from weights.tune import TuneInfeasibleError, TuneSpec, tune

    spec = TuneSpec.from_toml(args.spec) if args.spec else TuneSpec()
    G = _plant(args.plant)
    search = _search_for(args.plant, G)
    t0 = time.perf_counter()
    try:
        res = tune(G, spec, search=search, seed=args.seed)
    except TuneInfeasibleError as exc:
        if args.json:
            best = exc.best or {}
            print(json.dumps(jsonable({"error": str(exc), "closest_requirement": exc.closest_requirement,
                                       "best_params": best.get("params"), "candidates": len(exc.candidates)})))
        print(f"hinf-lmi tune: error: {exc}", file=sys.stderr)
        return 1
    elapsed = time.perf_counter() - t0
    m = res.metrics
    if args.json:
        K = res.design.K
        out = {
            "plant": args.plant,
            "weights": {"W1": _tf_json(res.W1), "W2": _tf_json(res.W2), "W3": _tf_json(res.W3)},
            "params": res.params,
            "gamma_opt": m["gamma_opt"], "gamma": m["gamma"], "gm_db": json_number(m["gm_db"]),
            "pm_deg": json_number(m["pm_deg"]), "bandwidth": json_number(m["bandwidth"]), "overshoot": m["overshoot"],
            "steady_state_error": m["s0"], "ks_peak": m["ks_peak"], "settling_time": json_number(m["settling_time"]),
            "controller": statespace_json(K),
            "candidates": len(res.candidates), "feasible": res.n_feasible,
            "pareto": [{"index": p["index"], "bandwidth": p["bandwidth"], "robustness": p["robustness"]}
                       for p in res.pareto],
            "timings": res.timings, "time_s": elapsed,
        }
        print(json.dumps(jsonable(out)))
        return 0
    p = res.params
    print(f"tune ({args.plant} plant): {res.n_feasible}/{len(res.candidates)} candidates meet the spec "
          f"in {elapsed:.2f} s (synthesis {res.timings['synthesis']:.2f} s, verification "
          f"{res.timings['verification']:.2f} s, step metrics {res.timings['step']:.2f} s)")
    print(f"  W1 = makeweight({p['w1_dc']:.4g}, {p['w1_crossover']:.4g}, {p['w1_hf']:.4g})   "
          f"W2 = {p['w2']:.4g}   W3 = makeweight({p['w3_dc']:.4g}, {p['w3_ratio'] * p['w1_crossover']:.4g}, "
          f"{p['w3_hf']:.4g})")
    print(f"  gamma_opt = {m['gamma_opt']:.4f}, gamma = {m['gamma']:.4f} (<= {spec.gamma_max:g})")
    print(f"  GM = {m['gm_db']:.2f} dB (>= {spec.gm_min_db:g}), PM = {m['pm_deg']:.2f} deg (>= {spec.pm_min_deg:g})")
    print(f"  bandwidth = {m['bandwidth']:.4g} rad/s, |S(0)| = {m['s0']:.3g} (<= {spec.s0_max:g}), "
          f"overshoot = {100 * m['overshoot']:.2f} % (<= {100 * spec.overshoot_max:g} %), "
          f"settling = {m['settling_time']:.4g} s, peak |KS| = {m['ks_peak']:.4g} (<= {spec.ks_max:g})")
    print(f"  controller order {res.design.K.nstates}; Pareto front: {len(res.pareto)} designs")
    return 0


def register(subparsers: Any) -> None:
    """Add the ``tune`` sub-command."""
    p = subparsers.add_parser(
        "tune", help="search W1/W2/W3 for a verified H-infinity design meeting margin and tracking specs",
        description="Latin-hypercube search of mixed-sensitivity weights (weights.tune); picks the verified "
        "design of highest bandwidth meeting gamma, GM, PM, |S(0)|, overshoot and |KS| limits.")
    p.add_argument("--plant", choices=("paper", "physical"), default="paper",
                   help="paper: Eq. 11; physical: linearized EHSS model (experiments.models.ehss)")
    p.add_argument("--spec", metavar="FILE.toml", default=None, help="TuneSpec as TOML (keys of weights.TuneSpec)")
    p.add_argument("--seed", type=int, default=0, help="seed of the candidate sample (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    p.set_defaults(func=_cmd_tune)
