# A real but small study: the normal condition (two datasets) and the other cost weights (one),
# short chains.
#   snakemake --cores 2 --configfile profiles/quick.yaml
# What is smaller than the paper: 20 generations per target instead of 300, targets 0.8-1.6 m/s
# instead of 0.4-2.0, one or two datasets per condition instead of 3/2. Trials, cost, modulator
# degree, A values, gait protocol and analyses are the paper's.
# The short body and the doubled delays are not run: in 20 generations per target the doubled
# delays' search found no walking sample here (it needs more generations), and the short body's
# run here predates the fix of its geometry (docs/known_differences.md, "Short body"); their settings stay below for `run:`.
# With 20 generations per target the samples stay near the start gait (about 1.1-1.35 m/s), so
# the generated gaits, ∫CoT and substitutions use targets and a speed range inside that span.
# body90 (beyond the paper, the README's example): a body scaled by 0.9, whose start gait rule
# start finds first (results/quick/body90/start.csv and start.log); its chains are a little
# slower than the normal body's, its gait targets inside its dataset's span.
results: results/quick
run: [normal, other_cost, body90]
conditions:
  normal:
    seeds: [1, 2]
    chains: {up: [1.3, 1.6], down: [1.2, 0.8], step: 0.1}
    generations: 20
    gait_targets: [1.1, 1.15, 1.2, 1.25, 1.3]
    cot_range: [1.1, 1.3]
  short_body:
    seeds: [1]
    chains: {up: [1.3, 1.4], down: [1.2, 0.6], step: 0.1}
    generations: 20
  double_delay:
    seeds: [1]
    chains: {up: [1.3, 1.6], down: [1.2, 0.8], step: 0.1}
    generations: 20
  other_cost:
    seeds: [1]
    chains: {up: [1.3, 1.6], down: [1.2, 0.8], step: 0.1}
    generations: 20
    gait_targets: [1.1, 1.15, 1.2, 1.25, 1.3]
    cot_range: [1.1, 1.3]
  body90:
    body: {scale: 0.9}
    seeds: [1]
    chains: {up: [1.2, 1.5], down: [1.1, 0.8], step: 0.1}
    generations: 20
    gait_targets: [1.0, 1.05, 1.1, 1.15, 1.2]
    cot_range: [1.0, 1.2]
    substitution: false
figures:                       # inside the span of the quick datasets
  fig8_speeds: [1.15, 1.25, 1.3]
  fig15_speed: 1.2
# The transitions study inside the quick modulators' span (1.1-1.3 m/s).
transitions:
  pairs: [[1.1, 1.3]]
