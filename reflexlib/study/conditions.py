"""The study's conditions as data: a config mapping → Setup, chains, modulator families.

``config.yaml`` (validated against ``workflow/schemas/config.schema.yaml``) names each condition
by a preset of :data:`reflexlib.physics.trial.PRESETS` (body, start vector, delays, cost weights; its own
``body``, ``start``, ``delay_factor`` or ``cost`` override them), seeds, chain targets,
generations, λ, A values, gait targets and the ∫CoT speed range; :func:`condition` turns one
of them into plain objects the
workflow's scripts pass to :mod:`reflexlib.search`, :mod:`reflexlib.modulator.pwls` and
:mod:`reflexlib.modulator.gait`. The four of the paper are the defaults (docs/protocol.md §4, Fig 18).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ..physics import params as P
from ..physics.controller import delays_of
from ..modulator.gait import GaitProtocol
from ..physics.model import BODIES, Body
from .paths import resolve
from ..search import ChainSettings, speed_targets
from ..search.start import StartSettings
from ..physics.trial import STARTS, Setup

__all__ = ["Condition", "ReplacedChain", "condition", "body_from_config", "families", "format_A",
           "check_config", "config_errors", "CONFIG_SCHEMA", "load_config", "validate_config",
           "FAMILIES", "PAPER_STARTS", "REPLACED_JSON", "check_replaced", "load_condition", "read_replaced",
           "replaced_path", "start_of"]

#: Gait families of one dataset: the A series (Fig 10), the 56 single substitutions (Figs 11–12),
#: the circuits (Fig 14).
FAMILIES = ("A", "substitution", "circuits")
#: a condition's record of its chains that lost walking and their replacements, in its chains folder
REPLACED_JSON = "replaced.json"


def body_from_config(spec) -> Body:
    """"normal", "short", or a mapping {scale, [mass, l0, name]} (a body scaled uniformly)."""
    if isinstance(spec, str):
        if spec not in BODIES:
            raise ValueError(f"unknown body {spec!r}; known: {sorted(BODIES)} or {{scale: ...}}")
        return BODIES[spec]
    spec = dict(spec)
    scale = float(spec.pop("scale"))
    if "l0" in spec:
        spec["l0"] = tuple(spec["l0"])
    return Body.scaled(scale, **spec)


def format_A(A: float) -> str:
    """A in file names and tables: 1, 10, 100, 1e4, 1e6."""
    A = float(A)
    if A == int(A) and A < 1000:
        return str(int(A))
    return f"{A:.0e}".replace("e+0", "e").replace("e+", "e")


@dataclass(frozen=True)
class ReplacedChain:
    """A dataset's chain that lost walking and the chain of another seed that stands in for it
    (:func:`load_condition`; docs/study.md, "A chain can lose walking")."""

    dataset: int
    chain: str
    seed: int
    why: str

    @property
    def lost(self) -> str:
        """The lost chain's folder name."""
        return f"seed{self.dataset}_{self.chain}"

    @property
    def replacement(self) -> str:
        """The folder name of the chain that stands in for it."""
        return f"seed{self.seed}_{self.chain}"


@dataclass(frozen=True)
class Condition:
    name: str
    setup: Setup
    seeds: tuple
    chains: dict
    generations: int
    popsize: int
    mu: int
    sigma0: float
    A: tuple
    M: int
    degree: int
    gait_targets: tuple
    cot_range: tuple
    max_miss: float
    #: the parameters of the single substitutions (Figs 11–12), in the paper's order
    #: (reflexlib.physics.params.NAMES): all 56 (config ``true``), none (``false``) or those listed
    substitution: tuple
    protocol: GaitProtocol = field(default_factory=GaitProtocol)
    #: given modulators {A: CSV path} instead of a search (e.g. the paper's published ones)
    modulators: dict | None = None
    #: the start search's settings (config start_search) when rule start finds the start gait
    start_search: dict | None = None
    #: its chains that lost walking, each with the chain of another seed that stands in for it
    #: (the record in its results, :func:`load_condition`); None when the condition was made from
    #: the config alone and they are not known (:attr:`replaced` then raises)
    replaced_record: tuple | None = None
    #: ``chains`` are the config's targets times this (config ``target_scale``); the published
    #: search logs file a chain target t under t / target_scale (docs/short_body_target.md)
    target_scale: float = 1.0

    @property
    def replaced(self) -> tuple:
        """Its chains that lost walking (:class:`ReplacedChain`), as the record in its results has
        them (docs/study.md, "A chain can lose walking"). Which chains a dataset merges is a fact
        of the results, not of the config: a condition made from the config alone does not know
        it and raises, naming :func:`load_condition`, rather than take the lost chain."""
        if self.replaced_record is None:
            raise ValueError(f"condition {self.name}: its chains that lost walking are a fact of the "
                             f"results (<results>/{self.name}/chains/{REPLACED_JSON}), not of the "
                             f"config; make it with reflexlib.study.load_condition(config, "
                             f"{self.name!r}), or pass them: condition(config, {self.name!r}, "
                             "replaced=read_replaced(replaced_path(results, name)))")
        return self.replaced_record

    def chain_seed(self, dataset: int, direction: str) -> int:
        """The seed of the ``direction`` chain of dataset ``dataset``: the dataset's own seed, or
        its replacement's (:class:`ReplacedChain`)."""
        for r in self.replaced:
            if r.dataset == int(dataset) and r.chain == direction:
                return r.seed
        return int(dataset)

    def chain_folders(self, dataset: int) -> dict:
        """``{direction: folder name}`` of the chains dataset ``dataset`` merges (docs/protocol.md §1)."""
        return {d: f"seed{self.chain_seed(dataset, d)}_{d}" for d in ("up", "down")}

    def chain_settings(self, seed: int, direction: str) -> ChainSettings:
        return ChainSettings(targets=self.chains[direction], generations=self.generations,
                             popsize=self.popsize, mu=self.mu, sigma0=self.sigma0, seed=int(seed),
                             chain=direction, setup=self.setup)

    @property
    def A_max(self) -> float:
        return max(self.A)

    def start_settings(self) -> StartSettings:
        """The start search of this condition (reflexlib.search.start): its setup and trials, the cost
        at the mean of its two first chain targets, the config's start_search."""
        if self.start_search is None:
            raise ValueError(f"condition {self.name}: its start is given ({self.setup.start}), not searched")
        target = round((self.chains["up"][0] + self.chains["down"][0]) / 2, 6)
        return StartSettings(setup=self.setup, target=target, **self.start_search)


#: The paper's start vectors by (body, delays) (reflexlib.physics.trial.STARTS); "auto" takes them.
PAPER_STARTS = {(s.body, s.delays): name for name, s in STARTS.items()}


def start_of(start: str, body, delays: tuple, name: str, results: str) -> tuple:
    """(Setup.start, searched) of condition ``name`` with config ``start``, its body (a name or a
    Body) and delays: a named vector or a CSV path as given; for "search", and for "auto" on a
    body or delays the paper did not run, the file ``<results>/<name>/start.csv`` rule start
    writes; "auto" on the paper's body and delays, the paper's start."""
    paper = PAPER_STARTS.get((body, tuple(delays))) if isinstance(body, str) else None
    if start == "search" or (start == "auto" and paper is None):
        return f"{results}/{name}/start.csv", True
    return (paper if start == "auto" else start), False


#: At most this many targets per chain (the paper's have 8 and 9).
MAX_TARGETS = 100


def _chains(name: str, ch: dict, scale: float = 1.0) -> dict:
    """The up and down chains' targets of condition ``name`` (config ``chains: {up, down, step}``),
    each times ``scale`` (config ``target_scale``; rounded to 1e-6 m/s)."""
    out = {}
    for d in ("up", "down"):
        n = round(abs(ch[d][1] - ch[d][0]) / ch["step"]) + 1
        if n > MAX_TARGETS:
            raise ValueError(f"conditions.{name}.chains.step {ch['step']:g} gives {n:,} targets for "
                             f"the {d} chain {ch[d]} (at most {MAX_TARGETS})")
        try:
            out[d] = speed_targets(ch[d][0], ch[d][1], ch["step"])
        except ValueError as e:
            raise ValueError(f"conditions.{name}.chains.step: {e} of the {d} chain") from None
        if scale != 1.0:
            out[d] = tuple(round(t * scale, 6) for t in out[d])
    return out


def read_replaced(path) -> tuple:
    """The :class:`ReplacedChain` entries of the record ``path`` (:data:`REPLACED_JSON`) as
    written, unchecked against a condition's seeds (``()`` when there is no record); a file that
    is not such a record raises ValueError naming it."""
    path = Path(path)
    if not path.exists():
        return ()
    try:
        return tuple(ReplacedChain(int(e["dataset"]), str(e["chain"]), int(e["seed"]), str(e["why"]))
                     for e in json.loads(path.read_text())["replaced"])
    except (ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{path}: not a record of replaced chains ({type(e).__name__}: {e}); it "
                         f"holds {{\"replaced\": [{{dataset, chain, seed, why}}, ...]}}") from None


def replaced_path(results, name: str) -> Path:
    """Where condition ``name`` keeps its record of replaced chains: ``<results>/<name>/chains/``
    :data:`REPLACED_JSON` (``results`` relative to the repository root)."""
    return resolve(results) / name / "chains" / REPLACED_JSON


def check_replaced(records, seeds: tuple, where: str = "replaced") -> tuple:
    """``records`` (:class:`ReplacedChain` entries, as :func:`read_replaced` gives them) as a
    tuple, checked against a condition's ``seeds``: each replaces a chain of one of the
    datasets, once, by a seed that is none of the datasets' and no other replacement's; a record
    that is not raises ValueError starting with ``where`` (the record's file, or its place)."""
    out = tuple(records)
    used, seen = set(seeds), set()
    for r in out:
        at = f"{where}: {r.lost} -> seed {r.seed}"
        if r.chain not in ("up", "down"):
            raise ValueError(f"{at}: chain must be up or down, got {r.chain!r}")
        if r.dataset not in seeds:
            raise ValueError(f"{at}: dataset {r.dataset} is not one of the seeds {list(seeds)}")
        if (r.dataset, r.chain) in seen:
            raise ValueError(f"{at}: {r.lost} is replaced twice")
        if r.seed in used:
            raise ValueError(f"{at}: seed {r.seed} is already a dataset's or another "
                             f"replacement's; a replacement needs a seed of its own")
        used.add(r.seed)
        seen.add((r.dataset, r.chain))
    return out


def _substitution(name: str, spec) -> tuple:
    """The substituted parameters of condition ``name`` (config ``substitution``): ``true`` all
    56, ``false`` none, a list those it names, in the paper's order; a name that is not one of
    the 56, or is named twice, raises ValueError."""
    if spec is True or spec is False:
        return tuple(P.NAMES) if spec else ()
    names = [str(k) for k in spec]
    unknown = [k for k in names if k not in P.INDEX]
    if unknown:
        import difflib
        close = {k: difflib.get_close_matches(k, P.NAMES, n=1) for k in unknown}
        said = ", ".join(f"{k!r}" + (f" (did you mean {c[0]}?)" if c else "") for k, c in close.items())
        raise ValueError(f"conditions.{name}.substitution: unknown parameter {said}; the 56 are "
                         f"reflexlib.physics.params.NAMES ({', '.join(P.NAMES[:3])}, ..., {P.NAMES[-1]})")
    twice = sorted({k for k in names if names.count(k) > 1}, key=P.INDEX.get)
    if twice:
        raise ValueError(f"conditions.{name}.substitution names {', '.join(twice)} more than once")
    return tuple(sorted(names, key=P.INDEX.get))


def condition(config: dict, name: str, replaced=None, record=None) -> Condition:
    """The condition ``name`` of a (validated) config, from ``config`` alone: it reads no file.
    ``replaced``, its chains that lost walking (:class:`ReplacedChain` entries, e.g.
    :func:`read_replaced` of its :func:`replaced_path`, read by the caller: the workflow reads
    each condition's once, workflow/rules/common.smk), is checked against its seeds
    (:func:`check_replaced`; ``record``, the file they were read from, is named by its
    messages). Without it the condition knows everything but which chains its datasets merge
    (:attr:`Condition.replaced` raises); :func:`load_condition` reads the record from the
    results. A condition with given modulators has none (docs/study.md, "A chain can lose
    walking")."""
    conds = config["conditions"]
    if name not in conds:
        raise ValueError(f"unknown condition {name!r}; the config has {sorted(conds)}")
    c = conds[name]
    # The preset (reflexlib.physics.trial.PRESETS) gives body, start, delays and cost weights; the
    # condition's own keys override it. Its start is then resolved (start_of): "auto" takes the
    # paper's start for the paper's bodies and delays and a searched one (rule start) for others.
    kw = {}
    if "delay_factor" in c:
        kw["delays"] = delays_of(c["delay_factor"])
    if "cost" in c:
        kw.update({k: float(c["cost"][k]) for k in ("alpha_c", "alpha_v", "alpha_t")})
    try:
        if "body" in c:
            kw["body"] = c["body"] if isinstance(c["body"], str) else body_from_config(c["body"])
        preset = Setup.named(c.get("setup", "normal"), name=name, T=int(c["trial_steps"]),
                             noise_start=int(c["noise_start"]), **kw)
        start, searched = start_of(c.get("start", "auto"), preset.body, preset.delays, name,
                                   config.get("results", "results"))
        setup = preset.replace(start=start)
    except ValueError as e:
        raise ValueError(f"conditions.{name}: {e}") from None
    gp = dict(config.get("gait_protocol", {}))
    if "gait_start_target" in c:        # the condition's own (the short body's: 0.8 × 1.251)
        gp["start_target"] = float(c["gait_start_target"])
    given = {float(a): str(p) for a, p in c["modulators"].items()} if c.get("modulators") else None
    A = tuple(sorted(given)) if given else tuple(float(a) for a in c["A"])
    if 1.0 not in A:
        raise ValueError(f"conditions.{name}.A must include 1 (the baseline), got {list(A)}")
    cot_range = tuple(float(v) for v in c["cot_range"])
    if not cot_range[0] < cot_range[1]:
        raise ValueError(f"conditions.{name}.cot_range must be [v_min, v_max] with v_min < v_max, "
                         f"got {list(cot_range)}")
    target_scale = float(c.get("target_scale", 1.0))
    chains = {"up": (), "down": ()} if given else _chains(name, c["chains"], target_scale)
    degree = int(c["degree"])
    n_targets = len(chains["up"]) + len(chains["down"])
    if not given and degree + 1 > n_targets:
        # a degree-D fit needs D + 1 distinct speeds; a dataset's samples gather around its targets
        raise ValueError(f"conditions.{name}.degree {degree} is too high for the samples: a "
                         f"degree-{degree} modulator needs at least {degree + 1} target speeds, "
                         f"the chains have {n_targets}")
    seeds = (1,) if given else tuple(int(s) for s in c["seeds"])
    if given:
        replaced = ()
    elif replaced is not None:
        replaced = check_replaced(replaced, seeds, where=str(record or f"conditions.{name}: replaced chains"))
    cond = Condition(
        name=name, setup=setup, seeds=seeds, replaced_record=replaced,
        chains=chains, target_scale=target_scale, generations=int(c["generations"]),
        popsize=int(c["popsize"]), mu=int(c["mu"]),
        sigma0=float(c["sigma0"]), A=A, M=int(c["M"]), modulators=given,
        degree=degree, gait_targets=tuple(float(v) for v in c["gait_targets"]),
        cot_range=cot_range, max_miss=float(c["max_miss"]),
        substitution=_substitution(name, c["substitution"]), protocol=GaitProtocol(**gp),
        start_search=dict(config.get("start_search", {})) if searched and not given else None)
    if not given:
        for d in ("up", "down"):          # the chain's own checks (popsize, mu, sigma0, ...)
            try:
                cond.chain_settings(cond.seeds[0], d)
            except ValueError as e:
                raise ValueError(f"conditions.{name}: {e}") from None
    return cond


def load_condition(config: dict, name: str, results=None) -> Condition:
    """:func:`condition` ``name`` with its record of the chains that lost walking read from
    ``results`` (default the config's ``results`` folder; :func:`replaced_path`), checked
    against its seeds (:func:`check_replaced`). The record is a fact of those results, not a
    setting: another results folder, or a new condition, has none. The notebooks and scripts
    that read a condition's datasets take it so."""
    c = config["conditions"].get(name, {})
    if c.get("modulators"):
        return condition(config, name)
    path = replaced_path(results if results is not None else config.get("results", "results"), name)
    return condition(config, name, replaced=read_replaced(path), record=path)


def families(cond: Condition, modulators: dict) -> dict:
    """The named modulator variants of each gait family, from ``modulators`` {A: Modulator}.

    * "A": one variant per A (``A=1``, ``A=10``, …);
    * "substitution": ``base`` (all A = 1) and, per parameter k of ``cond.substitution``, the
      A = 1 modulator with k's function taken from the largest A (Figs 11–12);
    * "circuits": ``base``, ``circuit1`` (G_HFL, l_off_HFL), ``circuit2`` (G_HAMHFL, l_off_HAM),
      ``circuits12`` and ``all`` (= the largest A) (Fig 14).
    """
    base, top = modulators[1.0], modulators[cond.A_max]
    out = {"A": {f"A={format_A(a)}": modulators[a] for a in cond.A}}
    if cond.substitution:
        out["substitution"] = {"base": base, **{k: base.replace([k], top) for k in cond.substitution}}
    out["circuits"] = {
        "base": base,
        "circuit1": base.replace(list(P.CIRCUIT_1), top),
        "circuit2": base.replace(list(P.CIRCUIT_2), top),
        "circuits12": base.replace(list(P.CIRCUIT_1 + P.CIRCUIT_2), top),
        "all": top,
    }
    return out


#: the schema every config is checked against (its keys, types, bounds and defaults)
CONFIG_SCHEMA = "workflow/schemas/config.schema.yaml"


def _where(path) -> str:
    """A place in the config as written: ``conditions.normal.chains``, ``transitions.pairs[0]``."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _unknown_keys(error) -> list[str]:
    """A schema error's lines for keys its schema does not allow there (``additionalProperties:
    false``): the key with its path, a close match, and the keys allowed there, from the schema."""
    import difflib
    import textwrap
    allowed = list(error.schema.get("properties", {}))
    where = _where(error.absolute_path)
    lines = []
    for key in [k for k in error.instance if k not in allowed]:
        close = difflib.get_close_matches(str(key), allowed, n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        lines.append(f"unknown key {_where([*error.absolute_path, key])}{hint}")
    there = f"under {where}" if where else "at the top level"
    lines += textwrap.wrap(f"keys allowed {there}: {', '.join(allowed)}", 100,
                           subsequent_indent="  ")
    return lines


def _error_lines(error) -> list[str]:
    """One schema error in a few lines: an unknown key as :func:`_unknown_keys` says it; of the
    alternatives of a ``oneOf``/``anyOf``, the most telling one's; else where it is and what."""
    from jsonschema.exceptions import best_match
    if error.validator == "additionalProperties" and error.schema.get("additionalProperties") is False:
        return _unknown_keys(error)
    if error.context:
        unknown = [e for e in error.context if e.validator == "additionalProperties"]
        if unknown or isinstance(error.instance, (dict, list)):
            return _error_lines(unknown[0] if unknown else best_match(error.context))
        # a value none of the alternatives takes: each alternative's word on it
        why = "; ".join(dict.fromkeys(e.message for e in error.context))
        return [f"{_where(error.absolute_path) or 'the config'}: {error.message} ({why})"]
    message = error.message if len(error.message) <= 200 else error.message[:197] + "..."
    return [f"{_where(error.absolute_path) or 'the config'}: {message}"]


def config_errors(config: dict, schema: dict) -> list[str]:
    """What is wrong with ``config`` by ``schema`` (the config's JSON schema, the source of every
    allowed key), in a few lines per error, in the config's order of places; [] when nothing."""
    from jsonschema import Draft202012Validator
    errors = sorted(Draft202012Validator(schema).iter_errors(config),
                    key=lambda e: [str(p) for p in e.absolute_path])
    return [line for e in errors for line in _error_lines(e)]


def check_config(config: dict, schema_path=CONFIG_SCHEMA, root=None) -> None:
    """Raise ValueError naming what is wrong with ``config`` by the schema at ``schema_path``
    (relative to ``root``, default the repository's; :func:`config_errors`), before Snakemake's
    own validation, which says it with the whole schema and config printed."""
    import yaml
    schema = yaml.safe_load(resolve(schema_path, root).read_text())
    lines = config_errors(config, schema)
    if lines:
        raise ValueError("config (checked against " + str(schema_path) + "):\n  "
                         + "\n  ".join(lines))


def validate_config(config: dict, root=None) -> dict:
    """``config`` checked (:func:`check_config`) and validated against :data:`CONFIG_SCHEMA`
    (relative to ``root``, default the repository's) with the schema's defaults filled in, in
    place, as the Snakefile does it (Snakemake's ``validate``; docs/configuration.md); returns
    it. Needs the ``workflow`` extra (Snakemake)."""
    from snakemake.utils import validate
    check_config(config, CONFIG_SCHEMA, root)
    validate(config, str(resolve(CONFIG_SCHEMA, root)))
    return config


def load_config(path="config.yaml", root=None, **override) -> dict:
    """The study's config as the workflow sees it: the YAML file ``path`` (relative to ``root``,
    default the repository's), its top-level keys ``override`` set as ``snakemake --config``
    would set them, checked and validated with the schema's defaults (:func:`validate_config`)."""
    import yaml
    config = yaml.safe_load(resolve(path, root).read_text())
    config.update(override)
    return validate_config(config, root)
