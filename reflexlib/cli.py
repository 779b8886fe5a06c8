"""Command line: ``reflexlib walk | bench | chain | gait | model | start | view | status``.

Each command prints what it measured. ``python -m reflexlib ...`` works the same.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

#: The speeds the paper's chains target (docs/protocol.md §1); a walk outside them gets a note.
PUBLISHED_SPAN = (0.4, 2.0)


def _setup(args):
    from .physics.trial import Setup
    setup = Setup.named(args.setup)
    if getattr(args, "steps", None) is not None:
        setup = setup.replace(T=args.steps)
    return setup


def _number(kind, minimum, strict, unit=""):
    """An argparse type: a finite ``kind`` >= ``minimum`` (> with ``strict``), else a usage error."""
    def parse(text):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a{'n integer' if kind is int else ' number'}")
        if not math.isfinite(v) or v < minimum or (strict and v == minimum):
            raise argparse.ArgumentTypeError(
                f"must be a finite number {'>' if strict else '>='} {minimum:g}{unit}, got {text}")
        return v
    return parse


_speed = _number(float, 0, True, " m/s")          # a gait's target
_cost_speed = _number(float, 0, False, " m/s")    # v_tar of a trial's cost
_count = _number(int, 1, False)


def _parameter_csv(path):
    """The 56 values of a parameter CSV (parameter,value); a modulator CSV is refused."""
    from .physics.paramfile import read_start
    return read_start(path)


def _fell(reason, steps: int, unfinished: str = "") -> str:
    """How a run ended, as walk and gait print it: ``fell=REASON`` (a name of
    :data:`reflexlib.physics.sim.FALL_REASONS`, None when it did not fall) with what the reason means and
    when (docs/objective.md, "One evaluation trial"). ``unfinished`` says why a run that did not fall
    failed all the same (a gait that ran out of control steps)."""
    from .physics.sim import CONTROL_DT, STOP_SPEED, STOP_WINDOW
    if reason is None:
        return "fell=None" + (f" ({unfinished})" if unfinished else "")
    what = {"contact": "the torso, the hip or a knee touched something",
            "pelvis_low": "the pelvis sank to the fall height",
            "unstable": "the simulation went unstable",
            "stopped": f"it stopped: |mean v_x| below {STOP_SPEED:g} m/s over "
                       f"{STOP_WINDOW * CONTROL_DT:g} s"}[reason]
    return f"fell={reason} ({what}, at t = {steps * CONTROL_DT:.2f} s)"


def cmd_walk(args) -> int:
    import numpy as np
    from .physics import params as P
    from .physics.trial import START_VECTORS, evaluate
    vectors = {"reference": P.REFERENCE_GAIT, "start": P.START_MEAN,
               **{k: v for k, v in START_VECTORS.items() if k != "normal"}}
    x = vectors[args.params] if args.params in vectors else _parameter_csv(args.params)
    setup = _setup(args)
    lo, hi = PUBLISHED_SPAN
    if not lo <= args.speed <= hi:
        print(f"note: --speed {args.speed:g} m/s is outside the paper's {lo}-{hi} m/s; it only sets "
              "the target v_tar of the cost f: the gait is the parameter set's own",
              file=sys.stderr)
    t = time.perf_counter()
    r = evaluate(np.asarray(x, float), args.speed, setup=setup, noise_seed=args.noise_seed)
    dt = time.perf_counter() - t
    print(f"walked={r.walked} steps={r.steps} ({r.steps * 0.005:.2f} s) distance={r.distance:.4f} m "
          f"speed={r.speed:.4f} m/s CoT={r.cot:.4f} f={r.cost:.2f} {_fell(r.fell_reason, r.steps)} "
          f"[{dt:.2f} s wall]")
    return 0


def cmd_bench(args) -> int:
    from .physics.bench import run_benchmark
    res = run_benchmark(repeats=args.repeats, workers=args.workers, trials=args.trials)
    if args.json:
        print(json.dumps(res, indent=1))
    return 0


def cmd_chain(args) -> int:
    from .search import ChainSettings, chain_targets, run_chain
    setup = _setup(args)
    targets = tuple(args.targets) if args.targets is not None else chain_targets(args.direction)
    s = ChainSettings(targets=targets, generations=args.generations, popsize=args.popsize,
                      mu=args.mu, sigma0=args.sigma0, seed=args.seed,
                      chain=args.direction if not args.targets else "custom", setup=setup)
    print(f"chain {s.chain} seed {s.seed}: targets {list(s.targets)}, {s.generations} generations, "
          f"λ={s.popsize}, μ={s.mu}, {s.trials} trials, {args.workers or 'all'} workers -> {args.out}",
          file=sys.stderr, flush=True)
    t = time.time()
    ds = run_chain(s, args.out, workers=args.workers, progress_every=args.progress_every,
                   wait=args.wait)
    print(f"{len(ds)} walking samples in {time.time() - t:.0f} s -> {args.out}/parts (summary.json)")
    return 0


def cmd_gait(args) -> int:
    """Generated gaits (docs/protocol.md §3) of a modulator CSV: one line per target, how it ended, and
    a one-line warning for a target outside the speed span of the modulator's data."""
    import warnings
    from .modulator.gait import GaitProtocol, generated_gait
    from .modulator.pwls import Modulator, SpanWarning, outside_span
    mod = Modulator.read_csv(args.modulator, degree=args.degree)
    span = ("speed span of its data unknown" if mod.speed_range is None else
            "fitted on data of {:.3f}-{:.3f} m/s".format(*mod.speed_range))
    print(f"{args.modulator}: a degree-{mod.degree} modulator, {span}", file=sys.stderr)
    protocol = GaitProtocol()
    for v in args.speed:
        note = outside_span(mod.speed_range, v)
        if note:
            print(f"reflexlib gait: warning: {note}", file=sys.stderr, flush=True)
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SpanWarning)        # said above, in one line
            g = generated_gait(mod, v, setup=_setup(args), protocol=protocol)
        short = f"not past {protocol.measure_to:g} m within {protocol.max_steps} control steps"
        print(f"v_tar={v:.3f} steady={g.steady} speed={g.speed:.5f} CoT={g.cot:.5f} "
              f"distance={g.distance:.2f} steps={g.steps} attempts={g.attempts} "
              f"{_fell(g.fell_reason, g.steps, '' if g.steady else short)} "
              f"[{time.perf_counter() - t:.2f} s]")
    return 0


def _body(text: str):
    """``--body``: a name of :data:`reflexlib.physics.model.BODIES` or a scale of the normal body
    (:meth:`reflexlib.physics.model.Body.scaled`, e.g. 0.9, as a condition's ``body: {scale: 0.9}``)."""
    from .physics.model import BODIES, Body
    if text in BODIES:
        return text
    try:
        scale = float(text)
    except ValueError:
        raise ValueError(f"--body must be one of {', '.join(sorted(BODIES))} or a scale of the "
                         f"normal body (e.g. 0.9), got {text!r}") from None
    try:
        return Body.scaled(scale)
    except ValueError as e:
        raise ValueError(f"--body {text}: {e}") from None


def cmd_model(args) -> int:
    from .physics.model import mjcf
    sys.stdout.write(mjcf(_body(args.body)))
    return 0


def cmd_start(args) -> int:
    """A start gait for a body and delays (reflexlib.search.start): written to --out, or exit status 1
    with the search's message when none is found within the budget."""
    from .physics.controller import DELAYS
    from .physics.model import Body
    from .physics.paramfile import write_start
    from .search.start import StartNotFound, StartSettings, find_start
    from .physics.trial import Setup
    if args.body == "short" and args.body_scale != 1:
        raise ValueError("give --body short or --body-scale, not both")
    setup = Setup(name=args.name, body=Body.scaled(args.body_scale) if args.body_scale != 1 else args.body,
                  delays=tuple(args.delay_factor * k for k in DELAYS),
                  **({"T": args.steps} if args.steps else {}))
    s = StartSettings(setup=setup, target=args.speed, generations=args.generations,
                      popsize=args.popsize, seed=args.seed, checks=args.checks, need=args.need)
    try:
        r = find_start(s, workers=args.workers)
    except StartNotFound as e:
        print(f"reflexlib start: {e}", file=sys.stderr)
        return 1
    write_start(args.out, r.x)
    print(f"start found in {r.seconds:.0f} s ({r.generations} generations, {r.trials} trials, from "
          f"{r.origin}): walks {r.walked} of {len(r.checks)} noisy trials -> {args.out}")
    return 0


def cmd_view(args) -> int:
    from .viz.view import main as view_main
    return view_main(args)


def _library_error(e: Exception) -> bool:
    """Bad input or a chain folder that cannot be used: said in one line, exit status 2."""
    search = sys.modules.get("reflexlib.search")       # loaded by the commands that use it
    chain_error = (search.ChainError,) if search is not None else ()
    return isinstance(e, (ValueError, OSError, KeyError) + chain_error)


def _window(c) -> str:
    """The span of a chain's rate when it is shorter than the chain's run (its latest hour)."""
    w = c.get("rate_window_s", 0.0)
    return f" (last {w / 60:.0f} min)" if 0 < w < c["seconds"] else ""


def _ago(seconds: float) -> str:
    """How long ago, in the unit that reads best: minutes, hours, days."""
    seconds = max(seconds, 0.0)
    if seconds < 60:
        return "under a minute ago"
    return f"about {_span(seconds)} ago"


def _span(seconds: float) -> str:
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h" if seconds < 2 * 86400 else f"{seconds / 86400:.1f} days"


def _last_generation(c: dict, now: float) -> str:
    """When a chain's last generation ended, from what the chain recorded
    (:func:`reflexlib.search.progress.last_generation_time`), with how long ago."""
    import time as _time
    t = c.get("last_time")
    if t is None:
        return "last generation: time not recorded (a run from before chain.log named its start)"
    stamp = _time.strftime("%Y-%m-%d %H:%M UTC", _time.gmtime(t))
    return f"last generation {stamp}, {_ago(now - t)}"


def cmd_status(args) -> int:
    """Every chain of the study under RESULTS with its state (done; running: a process holds its
    lock; starting: its run has begun and not yet taken it; stopped; not started), trials, rate, ETA
    (a chain of the plan's: when it finishes as the finished chains' cores pass to the others,
    ``finish_s`` of :func:`reflexlib.search.progress.study_status`; else at its own rate) and the
    time of its last generation (from its own records, not file dates), then its walking
    fraction per target: first the chains its last workflow run planned as jobs (without a plan, the chain
    folders found:
    ``<results>/<condition>/chains/*`` and one run level deeper), then the study's other chains
    (finished before, or left out of the run's targets; with their record of a replacement);
    then each kind of planned product present of planned; then the study in the workflow's
    progress line (:mod:`reflexlib.search.progress`: the chains' ETA is when the last planned chain
    job, started or not, finishes on this machine's cores) and where the logs are."""
    import time as _time
    from pathlib import Path
    from .search.progress import PLAN, items_eta, progress_line, study_status
    from .search import LOST_WALKING
    from .study import REPLACED_JSON, read_replaced
    root = Path(args.results)
    if not root.is_dir():
        raise ValueError(f"no results folder {root}")
    now = _time.time()
    st = study_status(root, now=now)
    if not st["chains"] and not st["products"] and not st["others"]:
        print(f"no chains under {root}")
        return 0
    every = {**st["chains"], **st["others"]}
    folders = {Path(c["folder"]) for c in every.values()}
    # each condition's record of replaced chains, read once for all its chains
    records = {p: read_replaced(p / REPLACED_JSON) for p in sorted({f.parent for f in folders})}

    def show(name, c, note=""):
        if c["state"] == "not started" and not c["running"]:
            planned = f": {c['trials']} trials planned" if c["trials"] else ""
            print(f"{name:40s} not started{planned}")
            return
        if c["state"] == "not started":
            print(f"{name:40s} starting: its run checks the physics before its first generation")
            return
        eta_s = c.get("finish_s", math.nan)             # as the cores pass to it, else at its rate
        eta_s = c["eta_s"] if eta_s != eta_s else eta_s
        eta = f", ETA {eta_s / 3600:.1f} h" if c["state"] != "complete" else ""
        print(f"{name:40s} {c['label']:11s} {c['trials_done']:6d}/{c['trials']} trials, "
              f"target {c['target']:.2f} gen {c['generation']}, {c['walking_samples']} walking, "
              f"{c['trials_per_s']:.2f} trials/s{_window(c)}{eta}, {_last_generation(c, now)}")
        for t, d in c["per_target"].items():
            first = "-" if d["first_walker"] is None else d["first_walker"]
            print(f"    {t:.2f} m/s: {d['generations']:3d} generations, walking {d['walking_fraction']:6.1%}, "
                  f"first walker in generation {first}")
        if c.get("without_walker", 0) >= LOST_WALKING:
            print(f"    lost walking: no trial walked in the last {c['without_walker']} generations; "
                  "the chain gains no sample again (README: \"A chain can lose walking\")")
        folder = Path(c["folder"])
        for r in records.get(folder.parent, ()):
            if r.lost == folder.name:
                print(f"    replaced in its dataset by {r.replacement} ({folder.parent / REPLACED_JSON}){note}")

    for name, c in st["chains"].items():
        show(name, c)
    if st["others"]:
        print("the study's chains that are no job of this run's plan (done before, or left out of "
              "its targets; not in the study line's totals):")
    for name, c in st["others"].items():
        show(name, c, "; not in this run's plan, nor in the study's totals")
    for kind, p in st["products"].items():
        under_way = (f" (the missing ones' jobs: {p['items']}/{p['items_total']} gaits{items_eta(p)})"
                     if p["items_total"] else "")
        print(f"{kind:40s} {p['done']}/{p['total']} present{under_way}")
    labels = [c["label"] for c in every.values()]
    print(f"every chain: {len(labels)}, " + ", ".join(
        f"{labels.count(k)} {k}" for k in ("done", "running", "starting", "stopped", "not started") if k in labels))
    print(f"study: {progress_line(st)}")
    if not st["planned"]:
        print(f"(chains found under {root}; a run of the workflow writes its plan, {root / PLAN}, "
              "with the chains not started and the other jobs)")
    print(f"per-chain logs: {root / 'logs'}/chain_<condition>_seed<S>_<direction>.log "
          f"(and <chain folder>/chain.log, every run's lines)")
    return 0


def main(argv=None) -> int:
    from .physics.model import BODIES
    from .physics.trial import SETUPS
    ap = argparse.ArgumentParser(prog="reflexlib", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)

    def with_setup(p):
        p.add_argument("--setup", default="normal", choices=SETUPS,
                       help="a preset of reflexlib.physics.trial.PRESETS")
        return p

    p = with_setup(sub.add_parser("walk", help="one evaluation trial"))
    p.add_argument("--speed", type=_cost_speed, default=1.25,
                   help="target speed v_tar (m/s) of the cost f; it does not change the gait")
    p.add_argument("--params", default="reference",
                   help="reference | start | short_body | double_delay | a CSV (parameter,value)")
    p.add_argument("--noise-seed", type=int, default=None, help="turn the optimisation noise on")
    p.add_argument("--steps", type=_count, default=None, help="trial length T in control steps")
    p.set_defaults(func=cmd_walk)

    p = sub.add_parser("bench", help="physics floor vs full trial, and trials/s with workers")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--trials", type=int, default=8, help="trials for the worker measurement")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_bench)

    p = with_setup(sub.add_parser("chain", help="one CMA-ES speed chain (resumable)"))
    p.add_argument("--direction", choices=["up", "down"], default="up")
    p.add_argument("--targets", type=_cost_speed, nargs="+", help="custom target list instead (m/s)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--generations", type=_count, default=300)
    p.add_argument("--popsize", type=_number(int, 2, False), default=20)
    p.add_argument("--mu", type=_count, default=10)
    p.add_argument("--sigma0", type=_number(float, 0, True), default=0.1)
    p.add_argument("--workers", type=_count, default=None, help="worker processes (default: all CPUs)")
    p.add_argument("--steps", type=_count, default=None, help="trial length T in control steps")
    p.add_argument("--progress-every", type=_count, default=1)
    p.add_argument("--wait", action="store_true",
                   help="wait for another process writing --out to end instead of stopping")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_chain)

    p = with_setup(sub.add_parser("gait", help="generated gaits of a modulator CSV"))
    p.add_argument("--modulator", required=True)
    p.add_argument("--speed", type=_speed, nargs="+", default=[1.0], help="target speeds v_tar (m/s)")
    p.add_argument("--degree", type=_number(int, 0, False), default=None,
                   help="refuse a modulator of another degree (e.g. a table cut short)")
    p.set_defaults(func=cmd_gait)

    p = sub.add_parser("model", help="print the MJCF of a body")
    p.add_argument("--body", default="normal",
                   help=f"{' | '.join(sorted(BODIES))} | a scale of the normal body (e.g. 0.9)")
    p.set_defaults(func=cmd_model)

    p = (sub.add_parser("start", help="find a start gait for a body and delays the paper did not run"))
    p.add_argument("--body", choices=["normal", "short"], default="normal",
                   help="the published body; with --body-scale, the normal body scaled")
    p.add_argument("--body-scale", type=_number(float, 0.3, False), default=1.0,
                   help="every sagittal length and mass of the normal body times this")
    p.add_argument("--delay-factor", type=_count, default=1, help="every sensory delay times this")
    p.add_argument("--speed", type=_speed, default=1.25, help="v_tar of the trials' cost (m/s)")
    p.add_argument("--generations", type=_number(int, 0, False), default=200, help="the budget")
    p.add_argument("--popsize", type=_number(int, 2, False), default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--checks", type=_count, default=10, help="noise seeds of the check")
    p.add_argument("--need", type=_count, default=8, help="of them that must walk the full trial")
    p.add_argument("--workers", type=_count, default=1)
    p.add_argument("--steps", type=_count, default=None, help="trial length T in control steps")
    p.add_argument("--name", default="custom", help="the condition's name in the log")
    p.add_argument("--out", required=True, help="the start CSV to write (parameter,value)")
    p.set_defaults(func=cmd_start)

    p = with_setup(sub.add_parser("view", help="interactive viewer with speed control"))
    p.add_argument("--modulator", default=None, help="modulator CSV (default: reference gait only)")
    p.add_argument("--speed", type=_speed, default=1.25)
    p.set_defaults(func=cmd_view)

    p = sub.add_parser("status", help="every chain's state, walking fraction and ETA under a results folder")
    p.add_argument("results", nargs="?", default="results")
    p.set_defaults(func=cmd_status)

    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except Exception as e:          # noqa: BLE001  (a library error is one line; a bug is not)
        if not _library_error(e):
            raise
        msg = " ".join(str(e).split()) if not isinstance(e, KeyError) else f"unknown key {e}"
        print(f"reflexlib {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"reflexlib {args.command}: interrupted"
              + ("; the checkpoint keeps every finished generation: run the same command to resume"
                 if args.command == "chain" else ""), file=sys.stderr)
        return 130
