# The paper's full study: Koseki, Hayashibe & Owaki (2024), PLOS Comput Biol 20(1): e1011771.
# Validated against workflow/schemas/config.schema.yaml (which documents every key and holds the
# defaults); a typo or a bad value stops the run before any job starts.
#
# To try a new condition, add it under the one `conditions:` key below (beside normal:, not in a
# second `conditions:` key, which would replace them all) and name it in `run:`; keys left out take
# the paper's normal values. For example a body scaled by 0.9, as a line under `conditions:`:
#
#     body90: {body: {scale: 0.9}, seeds: [1], gait_targets: [0.8, 0.9, 1.0, 1.1, 1.2]}
#
# and `run: [normal, short_body, double_delay, other_cost, body90]`; or keep it in a file of its
# own merged by `snakemake --configfile body90.yaml` (README, "Changing a condition").

results: results
workers: 2
progress_interval: 300         # seconds between the study's progress lines on the terminal
# Schwartz et al. (2008) supplementary spreadsheet for the human curves of Fig 8; not shipped.
human_data: ../shared/data/schwartz2008_gait.xls
# The published run's search logs per target (chain-swap check beside the published chains); not shipped.
published_logs: ../shared/data/published/search_targets.csv
run: [normal, short_body, double_delay, other_cost]
figure_condition: normal

conditions:
  normal:                      # docs/protocol.md §1–§4: 3 datasets
    setup: normal              # body, start vector, delays, cost: a preset of reflexlib.trial.PRESETS
    seeds: [1, 2, 3]
    chains: {up: [1.3, 2.0], down: [1.2, 0.4], step: 0.1}
    generations: 300
    popsize: 20
    mu: 10
    sigma0: 0.1
    trial_steps: 5000
    A: [1, 10, 100, 10000, 1000000]
    gait_targets: [0.75, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6]
    cot_range: [0.7, 1.6]
    substitution: true

  short_body:                  # Fig 18a: the 20%-shorter body; its datasets span ~0.3-1.16 m/s
    setup: short_body          # body short (the published model's geometry), start short_body
    seeds: [1, 2]
    chains: {up: [1.3, 1.6], down: [1.2, 0.4], step: 0.1}   # as the published run: 4 up targets
    target_scale: 0.8          # searched at 0.8 x those targets (1.04-1.28 up, 0.96-0.32 down): the
                               # speeds its published logs fit (docs/short_body_target.md)
    gait_targets: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1]
    cot_range: [0.5, 1.1]
    gait_start_target: 1.0008  # 0.8 x the protocol's 1.251, as its chain targets: at 1.251 its
                               # gaits fall (docs/short_body_target.md, "The generated gaits' start target")
    substitution: false

  double_delay:                # Fig 18b: every sensory delay doubled; A up to 10^2 only
    setup: double_delay        # delays (8, 4, 2), start double_delay
    seeds: [1, 2]
    sigma0: 0.045              # the published chains' smaller first step, estimated from their
                               # logs (docs/sigma0_double_delay.md); 0.1 finds almost no walker
    A: [1, 10, 100]
    substitution: false

  other_cost:                  # Fig 18c: the paper's alpha_c = 2500, alpha_v = 5, alpha_t = 0 ...
    setup: other_cost
    cost: {alpha_c: 2500, alpha_v: 5, alpha_t: 1}   # ... but its published search kept the torso
                               # term: its first walkers' f fit alpha_t = 1 (docs/known_differences.md)
    seeds: [1, 2]
    substitution: false

  published:                   # the paper's own modulators of normal dataset 1, analysed the same
    modulators:                # way (not shipped: run it by adding "published" to run:)
      "1": ../shared/data/published/modulator_normal1_A1.csv
      "1000000": ../shared/data/published/modulator_normal1_A1e6.csv

gait_protocol:                 # docs/protocol.md §3
  start_target: 1.251
  ramp_step: 0.005
  ramp_every: 10
  switch_x: 5.0
  measure_from: 20.0
  measure_to: 50.0
  max_steps: 100000
  retries: 20                  # a gait that falls is re-run with the window shifted by r ~ U(-2, 2) m
  offset_range: 2.0
  seed: 0                      # the offsets' seed (with v_tar and the attempt)

transitions:                   # beyond the paper: how fast can P(v) change speed? (notebook 07)
  A: [1]                       # the figure condition's first-dataset modulators to study
  pairs: [[0.8, 1.2], [1.0, 1.4], [0.8, 1.6]]   # each walked up and back down
  rates: [0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0, step]   # m/s²; step = instantaneous
  strategies: [ramp, strike, filter, strike_filter]
  phases: 5                    # start offsets within one stride

figures:
  fig8_speeds: [0.9, 1.25, 1.6]
  fig15_speed: 1.0
  fig15_distance: 30.0
  snapshot_every: 0.25
  video: true
  speed_control: true
