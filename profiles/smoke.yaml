# Smoke test: the whole DAG on tiny but real computation, in minutes (what CI runs).
#   snakemake --cores 2 --configfile profiles/smoke.yaml
# Short trials (2.5 s), 4 chain targets x 3 generations x 8 samples, degree-2 modulators, a short
# gait protocol.
results: results/smoke
progress_interval: 20
run: [normal, other_cost]
figure_condition: normal
conditions:
  normal:
    seeds: [1]
    chains: {up: [1.3, 1.4], down: [1.2, 1.1], step: 0.1}
    generations: 3
    popsize: 8
    mu: 4
    trial_steps: 500
    degree: 2
    noise_start: 100
    A: [1, 100]
    M: 10
    gait_targets: [1.0, 1.1, 1.2, 1.3]
    cot_range: [1.0, 1.3]
    # six of the 56 substitutions: the paper's three leaders (G_HFL, l_off_HAM, theta_ref), the
    # circuits' other two parameters, and one outside the circuits
    substitution: [G_SOL, G_HFL, G_HAMHFL, l_off_HFL, l_off_HAM, theta_ref]
  other_cost:
    cost: {alpha_c: 2500, alpha_v: 5, alpha_t: 0}
    seeds: [1]
    chains: {up: [1.3, 1.4], down: [1.2, 1.1], step: 0.1}
    generations: 3
    popsize: 8
    mu: 4
    trial_steps: 500
    degree: 2
    noise_start: 100
    A: [1, 100]
    M: 10
    gait_targets: [1.0, 1.1, 1.2, 1.3]
    cot_range: [1.0, 1.3]
    substitution: false
gait_protocol:
  switch_x: 1.0
  measure_from: 2.0
  measure_to: 4.0
  max_steps: 4000
  offset_range: 0.5            # retry offsets inside this short window
figures:
  fig8_speeds: [1.1, 1.2, 1.3]
  fig15_speed: 1.1
  fig15_distance: 3.0
  snapshot_every: 0.25
  video: true
  speed_control: true
transitions:                   # one short transition, two rates, two strategies, one start phase
  pairs: [[1.1, 1.3]]
  both_directions: false
  rates: [0.1, step]
  strategies: [ramp, strike]
  phases: 1
  lead: 3.0
  hold: 2.0
  baseline_measure: 3.0
  power_grid: 0.2
