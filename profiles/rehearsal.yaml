# The smoke profile with the paper's four conditions: the short body's and the doubled delay's
# downstream (datasets, modulators, circuit gaits, Fig 18, its settings and datasets beside the
# published, the verdicts) at smoke size, before the paper-scale chains finish. Read after the
# smoke profile, whose sizes it takes:
#   snakemake --cores 2 --configfile profiles/smoke.yaml profiles/rehearsal.yaml
# 4 min 29 s on 2 cores beside the running study (2026-12-24). The short body's gait targets
# lie inside the span its three generations reach (about 0.6-0.85 m/s); 8 of its 20 gaits walk.
results: results/rehearsal
run: [normal, short_body, double_delay, other_cost]
conditions:
  short_body:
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
    gait_targets: [0.65, 0.7, 0.75, 0.8]
    cot_range: [0.65, 0.8]
  double_delay:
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
