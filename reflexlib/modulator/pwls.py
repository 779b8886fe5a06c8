"""PWLS parameter modulator P(v): performance-weighted least squares (docs/protocol.md §2).

The dataset is sorted by measured speed; each sample's CoT is compared with the local mean CoT of its
neighbours in that order and weighted ``beta_i = A ** ((CoTbar_i - CoT_i) / CoTbar_i)``. Each of the
56 parameters gets a degree-6 polynomial ``P(v) = sum_k w_k v**k`` minimising
``||beta * (y - V w)||**2`` (beta multiplies the residual). A :class:`Modulator` holds the 56 x (D+1)
raw-speed monomial coefficients, in the format of the published ``modulator_*.csv`` files.

A modulator also knows what it was fitted on when known: A, M, the number of samples and the
*speed span* of the data (the slowest and fastest measured speed). Outside that span P(v)
extrapolates (docs/protocol.md §2 fits only the measured speeds), so :func:`outside_span` gives the
message that :func:`reflexlib.modulator.gait.generated_gait` warns with (:class:`SpanWarning`). The CSV stays
in the published format, byte for byte; the fit's record is a small JSON file beside it
(:func:`fit_record_path`: ``seed1_A1.csv`` -> ``seed1_A1.fit.json``), written by
:meth:`Modulator.to_csv` and read by :meth:`Modulator.read_csv`. A CSV without it (the published
files, modulators written before the record existed) reads with the metadata unknown (None).
"""
from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from ..physics.paramfile import check_names, read_parameter_table
from ..physics.params import BOUNDS, INDEX, N, NAMES, check_number

__all__ = ["local_mean_cot", "pwls_weights", "fit_modulator", "Modulator", "read_parameter_table",
           "SpanWarning", "outside_span", "fit_record_path"]

#: The fit's metadata kept in the record beside a modulator CSV (:func:`fit_record_path`).
FIT_KEYS = ("A", "M", "n_samples", "speed_range")


class SpanWarning(UserWarning):
    """A target speed outside the speed span of the data a modulator was fitted on."""


def outside_span(speed_range, v: float) -> str | None:
    """The warning for target ``v`` (m/s) outside ``speed_range`` (lo, hi) of a modulator's data;
    None when v lies within it or the span is unknown (None)."""
    if speed_range is None:
        return None
    lo, hi = speed_range
    if lo <= v <= hi:
        return None
    return (f"target {v:g} m/s is outside the speed span {lo:.3f}-{hi:.3f} m/s of the data this "
            "modulator was fitted on: P(v) extrapolates there, and the gait may fall or give NaN")


def fit_record_path(csv_path) -> Path:
    """The fit's record beside a modulator CSV: ``NAME.csv`` -> ``NAME.fit.json``."""
    return Path(csv_path).with_suffix(".fit.json")


def _read_fit_record(csv_path, degree: int) -> dict:
    """The metadata (:data:`FIT_KEYS`) of the record beside ``csv_path``, a modulator of
    ``degree``; {} when there is none. A record of another degree is refused (it is stale)."""
    f = fit_record_path(csv_path)
    if not f.is_file():
        return {}
    try:
        rec = json.loads(f.read_text())
        if not isinstance(rec, dict):
            raise ValueError(f"a JSON object is needed, got {type(rec).__name__}")
        span = rec.get("speed_range")
        if span is not None:
            lo, hi = (float(x) for x in span)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ValueError(f"speed_range must be two finite speeds lo <= hi, got {span}")
            rec["speed_range"] = (lo, hi)
        if rec.get("degree", degree) != degree:
            raise ValueError(f"it records a degree-{rec['degree']} modulator, the CSV is of degree "
                             f"{degree}: a stale record?")
    except (OSError, ValueError, TypeError) as e:
        raise ValueError(f"{f}: not a readable modulator fit record ({e})") from None
    return {k: rec.get(k) for k in FIT_KEYS}


def _check_M(M) -> int:
    if isinstance(M, bool) or not isinstance(M, (int, np.integer)) or M < 1:
        raise ValueError(f"window half-width M must be an integer >= 1, got {M!r}")
    return int(M)


def local_mean_cot(cot_sorted, M: int = 125) -> np.ndarray:
    """Local mean CoT of each sample of a speed-sorted dataset (docs/protocol.md §2).

    Sample i averages samples ``i-M ... i+M-1`` (2M samples, as in the published run), cut at the
    ends: ``max(0, i-M) ... min(n, i+M) - 1``. Vectorised with a cumulative sum.
    """
    c = np.asarray(cot_sorted, dtype=np.float64)
    if c.ndim != 1:
        raise ValueError(f"cot_sorted must be 1-D, got shape {c.shape}")
    M = _check_M(M)
    i = np.arange(c.size)
    lo, hi = np.maximum(i - M, 0), np.minimum(i + M, c.size)
    cs = np.concatenate(([0.0], np.cumsum(c)))
    return (cs[hi] - cs[lo]) / (hi - lo)


def _check_A(A) -> float:
    return check_number(A, "A", 1)


def pwls_weights(cot_sorted, A: float, M: int = 125) -> np.ndarray:
    """Weights ``beta_i = A ** ((CoTbar_i - CoT_i) / CoTbar_i)`` (docs/protocol.md §2); A >= 1."""
    A = _check_A(A)
    c = np.asarray(cot_sorted, dtype=np.float64)
    if c.ndim != 1 or c.size == 0:
        raise ValueError(f"cot_sorted must be a non-empty 1-D array, got shape {c.shape}")
    if not np.all(np.isfinite(c)) or np.any(c <= 0):
        raise ValueError("CoT values must be finite and > 0")
    cbar = local_mean_cot(c, M)
    return A ** ((cbar - c) / cbar)


def _unscale(a: np.ndarray, c: float, s: float) -> np.ndarray:
    """Coefficients ``a_j`` of u = (v - c)/s -> raw monomial ``w_k`` (binomial expansion)."""
    D = a.shape[0] - 1
    T = np.zeros((D + 1, D + 1))
    for j in range(D + 1):
        for k in range(j + 1):
            T[k, j] = math.comb(j, k) * (-c) ** (j - k) / s ** j
    return T @ a


def fit_modulator(dataset: pd.DataFrame, A: float, degree: int = 6, M: int = 125, *,
                  speed_col: str = "speed", cot_col: str = "cot") -> "Modulator":
    """Fit the 56 PWLS polynomials of a dataset (docs/protocol.md §2).

    ``dataset`` has one column per parameter (``NAMES``), the measured speed and the CoT. Rows with
    NaN/inf in these columns are dropped with a warning. Rows are stably sorted by speed; the fit
    is solved by lstsq on a centred/scaled Vandermonde matrix, then re-expanded to raw m/s.
    """
    A = _check_A(A)
    M = _check_M(M)
    if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)) or degree < 0:
        raise ValueError(f"degree must be an integer >= 0, got {degree!r}")
    if not isinstance(dataset, pd.DataFrame):
        raise ValueError(f"dataset must be a pandas DataFrame, got {type(dataset).__name__}")
    if len(dataset) == 0:
        raise ValueError("dataset is empty (no rows)")
    missing = [c for c in (*NAMES, speed_col, cot_col) if c not in dataset.columns]
    if missing:
        raise ValueError(f"dataset is missing {len(missing)} column(s): {', '.join(missing)}")
    Y = dataset.loc[:, list(NAMES)].to_numpy(dtype=np.float64)
    v = dataset[speed_col].to_numpy(dtype=np.float64)
    cot = dataset[cot_col].to_numpy(dtype=np.float64)
    ok = np.isfinite(Y).all(axis=1) & np.isfinite(v) & np.isfinite(cot)
    if not ok.all():
        warnings.warn(f"fit_modulator: dropped {int((~ok).sum())} of {ok.size} rows with NaN/inf "
                      "values", stacklevel=2)
        Y, v, cot = Y[ok], v[ok], cot[ok]
    need = degree + 1
    if v.size < need or np.unique(v).size < need:
        raise ValueError(f"a degree-{degree} fit needs at least {need} samples with distinct speeds; "
                         f"got {v.size} usable samples, {np.unique(v).size} distinct speeds")
    order = np.argsort(v, kind="mergesort")
    v, Y, cot = v[order], Y[order], cot[order]
    beta = pwls_weights(cot, A, M)
    c = 0.5 * (v[0] + v[-1])
    s = 0.5 * (v[-1] - v[0]) or 1.0  # a single speed (degree 0): no scaling
    U = np.vander((v - c) / s, need, increasing=True)
    a, *_ = np.linalg.lstsq(beta[:, None] * U, beta[:, None] * Y, rcond=None)
    w = _unscale(a, c, s).T
    return Modulator(w, A=A, M=M, n_samples=int(v.size), speed_range=(float(v[0]), float(v[-1])))


class Modulator:
    """Parameter modulator P(v): 56 raw-speed polynomials ``sum_k w_k v**k`` (docs/protocol.md §2).

    ``Modulator(coefficients)`` takes a (56, D+1) array in ``NAMES`` order. Evaluation is raw (no
    clipping) unless ``clip=True``, which clips to ``BOUNDS``. Metadata ``A``, ``M``,
    ``n_samples``, ``speed_range`` are None when unknown; ``degree`` is always known.
    """

    def __init__(self, coefficients, *, clip: bool = False, A=None, M=None, n_samples=None,
                 speed_range=None):
        w = np.array(coefficients, dtype=np.float64)
        if w.ndim != 2 or w.shape[0] != N or w.shape[1] < 1:
            raise ValueError(f"coefficients must have shape ({N}, degree+1), got {w.shape}")
        if not np.isfinite(w).all():
            raise ValueError("coefficients contain NaN or inf")
        w.setflags(write=False)
        self._w, self.clip = w, bool(clip)
        self.degree = w.shape[1] - 1
        self.A, self.M, self.n_samples = A, M, n_samples
        self.speed_range = None if speed_range is None else tuple(float(x) for x in speed_range)

    def __call__(self, v) -> np.ndarray:
        """P(v): shape (56,) for a scalar v, (len(v), 56) for a 1-D array; sum in increasing k."""
        x = np.asarray(v, dtype=np.float64)
        if x.ndim > 1:
            raise ValueError(f"v must be a scalar or 1-D, got shape {x.shape}")
        xs = x[..., None]
        out = np.zeros(x.shape + (N,))
        for k in range(self.degree + 1):
            out = out + self._w[:, k] * xs ** k
        return np.clip(out, BOUNDS[:, 0], BOUNDS[:, 1]) if self.clip else out

    @property
    def coefficients(self) -> pd.DataFrame:
        """Coefficients as a DataFrame indexed by parameter name, columns w0..wD."""
        return pd.DataFrame(self._w.copy(), index=pd.Index(NAMES, name="parameter"),
                            columns=[f"w{k}" for k in range(self.degree + 1)])

    @classmethod
    def from_coefficients(cls, df: pd.DataFrame, *, degree: int | None = None, source: str = "",
                          **kwargs) -> "Modulator":
        """From a table indexed by parameter (or with a ``parameter`` column), columns w0..wD.

        With ``degree`` the table must have exactly the columns w0..w{degree}: a table cut short
        (fewer columns) is refused instead of being taken as a lower degree. ``source`` prefixes
        the messages (a file name).
        """
        where = f"{source}: " if source else ""
        if "parameter" in df.columns:
            df = df.set_index("parameter")
        check_names([str(n) for n in df.index], f"{where}coefficient table")
        cols = [str(c) for c in df.columns]
        bad = [c for c in cols if not re.fullmatch(r"w\d+", c)]
        if bad or not cols:
            raise ValueError(f"{where}coefficient table needs columns w0..wD only; unexpected: {bad}")
        ks = sorted(int(c[1:]) for c in cols)
        if ks != list(range(len(ks))):
            raise ValueError(f"{where}coefficient columns must be contiguous w0..wD, got {sorted(cols)}")
        if degree is not None and len(ks) != degree + 1:
            raise ValueError(f"{where}a degree-{degree} modulator has columns w0..w{degree}, this table "
                             f"has {len(ks)} (w0..w{len(ks) - 1}): is it cut short, or of another "
                             "degree?")
        df = df.set_axis([str(n) for n in df.index], axis=0).set_axis(cols, axis=1)
        return cls(df.loc[list(NAMES), [f"w{k}" for k in ks]].to_numpy(dtype=np.float64), **kwargs)

    @classmethod
    def read_csv(cls, path, *, degree: int | None = None, **kwargs) -> "Modulator":
        """Read a published-format CSV (parameter,w0..wD) and the fit's record beside it
        (:func:`fit_record_path`); without a record the metadata stays None. Metadata given as
        keywords (``speed_range=...``) override the record's.

        Numbers are parsed by Python's ``float`` (correctly rounded), so writing and reading back
        is bit-identical. A bad file raises ``ValueError`` naming the file and, for a bad cell,
        its line, parameter and column (:func:`read_parameter_table`); ``degree`` as in
        :meth:`from_coefficients`.
        """
        mod = cls.from_coefficients(read_parameter_table(path), degree=degree, source=str(path),
                                    **kwargs)
        for k, v in _read_fit_record(path, mod.degree).items():
            if k not in kwargs:
                setattr(mod, k, v)
        return mod

    def to_csv(self, path) -> None:
        """Write the published format: columns parameter,w0..wD at full precision ('%.17g'), and
        the fit's record beside it (:func:`fit_record_path`; JSON, null where unknown), so the
        pair never disagrees."""
        self.coefficients.reset_index().to_csv(path, index=False, float_format="%.17g")
        rec = {k: getattr(self, k) for k in FIT_KEYS}
        rec["speed_range"] = None if self.speed_range is None else [float(x) for x in self.speed_range]
        fit_record_path(path).write_text(json.dumps({"degree": self.degree, **rec}, indent=1) + "\n")

    def replace(self, names, other: "Modulator") -> "Modulator":
        """New modulator with the functions of ``names`` taken from ``other`` (degrees zero-padded).

        The result keeps ``clip``; its fit metadata (A, M, ...) is None, as it is a hybrid, except
        the speed span when both share it (two fits of the same data).
        """
        names = [names] if isinstance(names, str) else list(names)
        unknown = [n for n in names if n not in INDEX]
        if unknown:
            raise ValueError(f"unknown parameter name(s): {', '.join(map(str, unknown))}")
        D = max(self.degree, other.degree)
        w = np.zeros((N, D + 1))
        w[:, : self.degree + 1] = self._w
        rows = [INDEX[n] for n in names]
        w[rows] = 0.0
        w[rows, : other.degree + 1] = other._w[rows]
        span = self.speed_range if self.speed_range == other.speed_range else None
        return Modulator(w, clip=self.clip, speed_range=span)

    def __repr__(self) -> str:
        meta = ", ".join(f"{k}={getattr(self, k)!r}" for k in ("A", "M", "n_samples", "speed_range")
                         if getattr(self, k) is not None)
        return f"Modulator(degree={self.degree}{', ' + meta if meta else ''}, clip={self.clip})"
