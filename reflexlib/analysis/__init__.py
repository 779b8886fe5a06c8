"""The numbers behind the figures: CoT curves, ∫CoT, substitution rankings, gait cycles, human data.

Pure functions over plain tables; no simulation here (docs/protocol.md §3–§4), one module per
concept, every name importable from here (``from reflexlib import analysis``; ``analysis.rule_table``):

* :mod:`~reflexlib.analysis.cot`: CoT curves, ∫CoT, relative ∫CoT, the substitution ranking;
* :mod:`~reflexlib.analysis.rules`: which gaits enter a fit (the point rule), the ∫CoT tables of
  Figs 10, 12, 14 and 18, the leave-one-target-out check;
* :mod:`~reflexlib.analysis.cycles`: stance phases, gait cycles, cycle averages, swing profiles;
* :mod:`~reflexlib.analysis.tracking`: speed tracking (Fig 9);
* :mod:`~reflexlib.analysis.energy`: metabolic energy per muscle (Fig 15);
* :mod:`~reflexlib.analysis.human`: the human gait data, R and clinical angles (Fig 8).

Gait results are tables with columns ``target, steady, speed, cot`` (one row per generated gait)
plus key columns such as ``A``, ``param`` or ``dataset``. Per-step traces are DataFrames with the
columns of :data:`reflexlib.physics.trace.TRACE_COLUMNS` (``time``, ``x``, ``stance_r``, ``hip_r``,
``grf_z_r``, ``u_HFL_r``, ``power_HFL_r``, ...).

Conventions (the published scripts', docs/published_numbers.md, unless said otherwise):

* ∫CoT = Σ CoT(v_j)·Δv with v_j = ``np.linspace(v_min, v_max, n)`` (both ends included) and
  Δv = (v_max − v_min)/n, n = 200 (:func:`integrated_cot`, docs/protocol.md §4).
* A relative ∫CoT (Figs 10, 14, 18) is the ratio of the integrals, ∫CoT_A / ∫CoT_1 per dataset.
  (The paper's Fig 10 *bars* are instead the mean of point-wise curve ratios, CoT_A(v)/CoT_1(v)
  over the grid: docs/published_numbers.md gives both; we report the ratio of integrals.)
* mean ± std over datasets uses ``np.std`` (``ddof=0``) as the published scripts do (n = 2–3;
  the std is NaN for a single dataset);
  mean ± std over gait cycles uses ``ddof=0`` too (a description of the cycles seen). Both are
  keywords.
* A (key, dataset) whose curve cannot be fitted (fewer than 3 usable gaits) gives NaN; ``n``
  counts the finite values.
* Cycle percentages run 0..100 %, also for the human data (the spreadsheet's 0–1 is scaled).
* Speed tracking (Fig 9) is measured against a centred 1 s moving average of the instantaneous
  v_x, as the published numbers are (:func:`moving_average_tracking`); the stride-averaged
  speed (:func:`stride_speeds`, :func:`tracking_lag`) is ours, shown beside it.
"""
from .cot import (CotCurve, cot_curve, integrated_cot, relative_integrated_cot,
                  substitution_ranking)
from .cycles import MIN_PHASE, cycle_average, gait_cycles, stance_phases, swing_profile
from .energy import muscle_energy
from .human import (HUMAN_GROUP_SPEEDS, HUMAN_VARIABLES, cross_correlation, model_to_clinical_angles,
                    read_human_gait)
from .rules import (POINT_RULE, RANGE_GRID, leave_one_out, paired_integrals, point_rule, ranked,
                    rule_range, rule_table, table_ranges)
from .tracking import moving_average_tracking, stride_speeds, tracking_lag

__all__ = [
    "CotCurve", "cot_curve", "integrated_cot", "relative_integrated_cot", "substitution_ranking",
    "stance_phases", "gait_cycles", "cycle_average", "swing_profile", "muscle_energy", "HUMAN_GROUP_SPEEDS",
    "HUMAN_VARIABLES", "read_human_gait", "cross_correlation", "model_to_clinical_angles",
    "paired_integrals", "rule_table", "rule_range", "point_rule", "table_ranges", "leave_one_out", "ranked",
    "POINT_RULE", "RANGE_GRID", "stride_speeds", "tracking_lag", "moving_average_tracking",
    "MIN_PHASE",
]
