"""Sub-command ``hinf-lmi export``: a designed controller as C99 code or discrete matrices for a real-time target.

``--design`` is what ``hinf-lmi design --json`` writes (one JSON record per line; its ``controller`` holds
``A, B, C, D``) or any ``{"controller": {"A", "B", "C", "D"}}`` file; the controller is continuous-time.
``--order N`` first reduces it by balanced truncation: with ``--problem FILE`` (``G``, ``W1``, ``W2``, ``W3`` in the
``design`` format) through :func:`hinf_lmi.reduce`, re-verified on the full plant against 1.05 × the full-order γ
(the 5 % criterion of :func:`hinf_lmi.reduction_table`); without it by :func:`control.balred` (the same SLICOT
AB09MD truncation) and reported *unverified*.  The controller is then sampled at ``--rate``
(:func:`hinf_lmi.discretize_controller`, Tustin by default) and written by :func:`hinf_lmi.export_c` and
:func:`hinf_lmi.write_export` (``--format c``: ``NAME.h``, ``NAME.c``, ``README.md``) or as ``NAME.json``
(``--format json``: ``dt`` and the discrete ``A, B, C, D``).  The rate must be at least twice the loop's gain
crossover (with ``--problem``) or the given ``--bandwidth``, else twice the controller's fastest pole.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments.cli.args import checked_arg, out_dir_arg, positive_arg, positive_int_arg

#: The reduced controller must achieve at most this multiple of the full-order γ (reduction_table's 5 %).
REDUCED_GAMMA_FACTOR = 1.05


@dataclass(frozen=True)
class _Design:
    """What :func:`hinf_lmi.reduce` reads of a design: the controller, its γ and the bound."""

    K: Any
    gamma: float
    gamma_b: float


def read_design(path: str, record: int | None = None) -> tuple[Any, dict]:
    """The continuous controller of a design file and its record.

    Raises
    ------
    InputError
        Unreadable file, not JSON / JSON lines, no ``controller`` with ``A, B, C, D``, several records without
        ``record``, or matrices of inconsistent sizes.
    """
    import control
    import numpy as np

    from hinf_lmi.errors import InputError

    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise InputError(f"cannot read design file {p}: {exc.strerror or exc}") from None
    try:
        data = json.loads(text)
        items = data if isinstance(data, list) else [data]
    except json.JSONDecodeError:
        try:
            items = [json.loads(line) for line in text.splitlines() if line.strip()]
        except json.JSONDecodeError as exc:
            raise InputError(f"{p}: neither JSON nor JSON lines ({exc.msg} at line {exc.lineno})") from None
    if not items:
        raise InputError(f"{p}: holds no design record")
    if record is None:
        if len(items) > 1:
            raise InputError(f"{p} holds {len(items)} design records: choose one with --record 0..{len(items) - 1}")
        record = 0
    if not 0 <= record < len(items):
        raise InputError(f"--record {record} is out of range: {p} holds {len(items)} record(s)")
    rec = items[record]
    ctrl = rec.get("controller") if isinstance(rec, dict) else None
    if not isinstance(ctrl, dict) or any(k not in ctrl for k in ("A", "B", "C", "D")):
        raise InputError(f"{p}: record {record} has no \"controller\" with \"A\", \"B\", \"C\", \"D\" (the format of "
                         "hinf-lmi design --json)")
    try:
        D = np.atleast_2d(np.asarray(ctrl["D"], dtype=float))
        A = np.asarray(ctrl["A"], dtype=float)
        n = A.shape[0] if A.size else 0
        A = A.reshape(n, n)
        B = np.asarray(ctrl["B"], dtype=float).reshape(n, D.shape[1])
        C = np.asarray(ctrl["C"], dtype=float).reshape(D.shape[0], n)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{p}: the controller matrices are not numeric or their sizes do not agree ({exc})") from None
    for M in (A, B, C, D):
        if not np.all(np.isfinite(M)):
            raise InputError(f"{p}: the controller has non-finite entries")
    return control.ss(A, B, C, D), rec


def _run(args: argparse.Namespace) -> int:
    import control
    import numpy as np

    from experiments.jsonsafe import jsonable
    from experiments.studies.lmi_vs_riccati import problem_from_dict, read_problem_file
    from hinf_lmi import closed_loop, discretize_controller, export_c, generalized_plant, hinf_norm, margins, reduce
    from hinf_lmi import write_export as write_files
    from hinf_lmi.errors import InputError

    K, rec = read_design(args.design, args.record)
    prob = None
    if args.problem:
        items = read_problem_file(args.problem)
        if len(items) != 1:
            raise InputError(f"{args.problem} holds {len(items)} problems: give a file with the design's one problem")
        prob = problem_from_dict(items[0])
    bandwidth = args.bandwidth
    if prob is not None and bandwidth is None and prob.G.ninputs == 1 and prob.G.noutputs == 1:
        bandwidth = float(margins(prob.G, K).wc_gain)
        if not np.isfinite(bandwidth) or bandwidth <= 0:
            bandwidth = None
    reduction: dict = {"order": int(K.nstates), "reduced": False}
    if args.order is not None:
        if not 1 <= args.order < K.nstates:
            raise InputError(f"--order {args.order} is out of range: the controller has {K.nstates} states, so give "
                             f"1 ≤ N ≤ {K.nstates - 1}")
        if prob is not None:
            gp = generalized_plant(prob.G, prob.W1, prob.W2, prob.W3)
            g_full = float(hinf_norm(closed_loop(gp.P, K, gp.nmeas, gp.ncon))[0])
            bound = REDUCED_GAMMA_FACTOR * g_full
            r = reduce(_Design(K, g_full, bound), args.order, "balanced", gp, G=prob.G)
            K = r.K_red
            reduction = {"order": int(K.nstates), "reduced": True, "verified": True, "status": r.status,
                         "gamma": r.gamma, "full_gamma": g_full, "bound": bound,
                         "note": f"re-verified on the full plant of {args.problem}: {r.status}"}
        else:
            K = control.balred(K, args.order, method="truncate")
            reduction = {"order": int(K.nstates), "reduced": True, "verified": False, "status": "unverified",
                         "note": "reduced without the plant (no --problem): closed-loop stability and γ are "
                                 "unverified"}
    wp = args.prewarp_frequency
    if args.method == "prewarp" and wp is None:
        if bandwidth is None:
            raise InputError("--method prewarp needs --prewarp-frequency (rad/s) or --problem (prewarp at the "
                             "crossover)")
        wp = bandwidth
    Kd = discretize_controller(K, args.rate, args.method, prewarp_frequency=wp if args.method == "prewarp" else None,
                               bandwidth=bandwidth)
    out = Path(args.out)
    if args.format == "c":
        files = export_c(Kd, name=args.name, precision=args.precision, bandwidth=bandwidth)
        note = reduction.get("note", "full order")
        files["README.md"] += (f"\nSource: `{args.design}` record {args.record or 0} ({rec.get('name', 'design')}), "
                               f"sampled at {args.rate:g} Hz by {args.method}; {note}.\n")
        paths = write_files(files, out)
    else:
        out.mkdir(parents=True, exist_ok=True)
        p = out / f"{args.name}.json"
        doc = {"name": args.name, "dt": float(Kd.dt), "rate_hz": float(args.rate), "method": args.method,
               "A": np.asarray(Kd.A, dtype=float).tolist(), "B": np.asarray(Kd.B, dtype=float).tolist(),
               "C": np.asarray(Kd.C, dtype=float).tolist(), "D": np.asarray(Kd.D, dtype=float).tolist(),
               "reduction": reduction, "source": {"design": str(args.design), "record": args.record or 0}}
        p.write_text(json.dumps(jsonable(doc), indent=1, allow_nan=False))
        paths = [p]
    status = reduction.get("status", "full order")
    print(f"exported {Kd.nstates}-state controller at {args.rate:g} Hz ({args.method}, {status}): "
          f"{', '.join(str(q) for q in paths)}")
    if reduction.get("reduced") and reduction.get("status") != "ok":
        print(f"hinf-lmi export: warning: the reduced controller is {reduction['status']}: {reduction['note']}",
              file=sys.stderr)
    return 0


def register(subparsers: Any) -> None:
    """Add the ``export`` sub-command."""
    p = subparsers.add_parser("export", help="export a designed controller as C code or discrete matrices",
                              description=__doc__)
    p.add_argument("--design", required=True, help="design JSON (hinf-lmi design --json output or {\"controller\"})")
    p.add_argument("--record", type=checked_arg("--record", int, lambda v: v >= 0, "an integer >= 0"), default=None,
                   help="which record of a multi-record design file (0-based)")
    p.add_argument("--rate", required=True, type=positive_arg("--rate"), help="sample rate [Hz]")
    p.add_argument("--order", type=positive_int_arg("--order"), default=None,
                   help="reduce to N states first (balanced truncation)")
    p.add_argument("--problem", default=None, help="problem JSON (G, W1, W2, W3) to re-verify a reduced controller")
    p.add_argument("--method", choices=("tustin", "prewarp", "zoh"), default="tustin")
    p.add_argument("--prewarp-frequency", type=positive_arg("--prewarp-frequency"), default=None,
                   help="rad/s (default with --problem: the crossover)")
    p.add_argument("--bandwidth", type=positive_arg("--bandwidth"), default=None,
                   help="rad/s the rate is checked against (default: the crossover with --problem, else the "
                        "controller's fastest pole)")
    p.add_argument("--format", choices=("c", "json"), required=True)
    p.add_argument("--precision", choices=("double", "single"), default="double")
    p.add_argument("--name", default="hinf_ctrl", help="C identifier prefix and file stem")
    p.add_argument("--out", required=True, type=out_dir_arg, help="output directory (created if needed)")
    p.set_defaults(func=_run)
