$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  The study's configuration (config.yaml). Every condition is data: a body, a delay factor, cost
  weights, seeds, chain targets, generations, population, A values, gait targets and the ∫CoT
  speed range. Keys left out of a condition take the paper's normal values given here as defaults.
type: object
additionalProperties: false
required: [conditions, run]
properties:
  results:
    type: string
    minLength: 1
    pattern: "\\S"
    default: results
    description: directory that receives every product of the run (not empty, not /)
  workers:
    type: integer
    minimum: 1
    default: 2
    description: >
      worker processes of one heavy job (a chain, a gait sweep): its threads. Not a setting
      of the study (a dataset does not depend on it): changing it reruns no job
  progress_interval:
    type: number
    minimum: 0
    default: 300
    description: >
      seconds between the study's progress lines on the terminal (chains and trials done,
      walking fraction, ETA, products present; reflexlib.progress); 0 prints none. Not a setting
      of the study: changing it reruns no job
  human_data:
    type: [string, "null"]
    default: null
    description: path of Schwartz et al. 2008's spreadsheet (Fig 8); null to leave the human curves out
  published_logs:
    type: [string, "null"]
    default: null
    description: >
      path of the published run's search logs per target (search_targets.csv of the data folder),
      beside which the chain-swap check (chain_swaps) sets our samples per target; null: ours alone
  chain_swaps:
    type: object
    additionalProperties: false
    default: {}
    description: >
      beyond the paper (reflexlib.swaps, rule chain_swaps): refit the A = 1 modulator of one
      dataset of the figure condition with another dataset's up or down chain and run its
      generated gaits, to find which chain makes its gaits fall
    properties:
      dataset: {type: integer, minimum: 0, default: 1, description: the dataset whose chains are swapped (a seed of the figure condition)}
  run:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string}
    description: the conditions to run, by name
  figure_condition:
    type: string
    default: normal
    description: the condition whose first dataset draws the single-dataset figures (7–9, 15–17)
  figures:
    type: object
    additionalProperties: false
    default: {}
    properties:
      fig8_speeds:
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [0.9, 1.25, 1.6]
      fig15_speed: {type: number, exclusiveMinimum: 0, default: 1.0}
      fig15_start_target:
        type: number
        exclusiveMinimum: 0
        default: 1.21
        description: >
          m/s, the target of Fig 15-17's runs while the reference gait walks (the published Fig 15
          script's 1.21; the generated gaits' protocol has 1.251, gait_protocol.start_target)
      fig15_work_factor:
        type: number
        minimum: 0
        default: 1.0
        description: >
          weight of the shortening work in Fig 15's energy per muscle (the published script's
          per-muscle energy has none: 1; the cost and every CoT keep docs/objective.md's 1.25)
      fig15_distance: {type: number, exclusiveMinimum: 0, default: 30.0}
      snapshot_every: {type: number, exclusiveMinimum: 0, default: 0.25}
      video: {type: boolean, default: true}
      speed_control: {type: boolean, default: true}
  transitions:
    type: object
    additionalProperties: false
    default: {}
    description: >
      beyond the paper (notebook 07, reflexlib.transitions): from a steady gait at v1 change the
      target to v2 at each rate with each way of applying P(v), from several start phases
    properties:
      A:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 1}
        default: [1]
        description: A values of the figure condition's first-dataset modulators to study
      pairs:
        type: array
        minItems: 1
        items: {type: array, items: {$ref: "#/$defs/speed"}, minItems: 2, maxItems: 2}
        default: [[0.8, 1.2], [1.0, 1.4], [0.8, 1.6]]
        description: speed pairs [v1, v2] (m/s)
      both_directions: {type: boolean, default: true, description: also walk each pair v2 → v1}
      rates:
        type: array
        minItems: 1
        uniqueItems: true
        items:
          oneOf:
            - {type: number, exclusiveMinimum: 0}
            - {const: step}
        default: [0.05, 0.1, 0.2, 0.5, 1.0, step]
        description: ramp rates of the target (m/s²); step = instantaneous
      strategies:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: string, enum: [ramp, strike, filter, strike_filter]}
        default: [ramp, strike, filter, strike_filter]
      phases: {type: integer, minimum: 1, default: 5, description: start offsets within one stride}
      filter_tau: {type: number, exclusiveMinimum: 0, default: 1.0, description: "s, first-order filter"}
      lead: {type: number, exclusiveMinimum: 0, default: 15.0, description: s walked at v1 after the switch before the first start}
      hold: {type: number, exclusiveMinimum: 0, default: 20.0, description: s to walk after the target reached v2 (success)}
      tolerance: {type: number, exclusiveMinimum: 0, default: 0.05, description: m/s settling band around v2}
      reach_tolerance: {type: number, exclusiveMinimum: 0, default: 0.01, description: m/s, the target reached v2}
      baseline_measure: {type: number, exclusiveMinimum: 0, default: 30.0, description: s of steady strides per baseline}
      band_margin: {type: number, minimum: 0, default: 0.01, description: m/s beyond the steady gait's stride speeds}
      power_grid: {type: number, exclusiveMinimum: 0, default: 0.1, description: m/s between the steady-power baselines}
  gait_protocol:
    type: object
    additionalProperties: false
    default: {}
    description: docs/protocol.md §3, every number of the generated gait
    properties:
      start_target: {type: number, exclusiveMinimum: 0, default: 1.251}
      ramp_step: {type: number, exclusiveMinimum: 0, default: 0.005}
      ramp_every: {type: integer, minimum: 1, default: 10}
      switch_x: {type: number, minimum: 0, default: 5.0}
      measure_from: {type: number, minimum: 0, default: 20.0}
      measure_to: {type: number, exclusiveMinimum: 0, default: 50.0}
      max_steps: {type: integer, minimum: 1, default: 100000}
      retries:
        type: integer
        minimum: 0
        default: 20
        description: re-runs of a generated gait that falls, each with the window shifted by one offset r (0 = the single run at r = 0)
      offset_range: {type: number, minimum: 0, default: 2.0, description: "m; r ~ U(-offset_range, offset_range)"}
      seed: {type: integer, minimum: 0, default: 0, description: seed of the offsets (with v_tar and the attempt)}
  start_search:
    type: object
    additionalProperties: false
    default: {}
    description: >
      beyond the paper (reflexlib.start, rule start): the search for the start gait of a
      condition whose start is "search" (or "auto" on a body or delay the paper did not run),
      at the mean of its two first chain targets, with the condition's trials
    properties:
      generations: {type: integer, minimum: 0, default: 200, description: "the budget: CMA-ES generations of popsize trials (a body scaled by 1.1 needed 166)"}
      popsize: {type: integer, minimum: 3, default: 20, description: "CMA-ES λ (reflexlib.search.MIN_POPSIZE)"}
      mu: {type: integer, minimum: 1, default: 10}
      sigma0: {type: number, exclusiveMinimum: 0, default: 0.1}
      seed: {type: integer, minimum: 0, default: 1}
      checks: {type: integer, minimum: 1, default: 10, description: noise seeds of the check}
      need: {type: integer, minimum: 1, default: 8, description: of them that must walk the full trial}
  conditions:
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/condition"}
$defs:
  speed: {type: number, minimum: 0, maximum: 5}
  gait_speed: {type: number, exclusiveMinimum: 0, maximum: 5}
  condition:
    type: object
    additionalProperties: false
    properties:
      setup:
        type: string
        default: normal
        description: >
          a preset of reflexlib.trial.PRESETS (normal, short_body, double_delay, other_cost): the
          body, start vector, delays and cost weights that the keys below override
      body:
        description: '"normal", "short" (the published 20%-shorter body; reflexlib.model.BODIES) or {scale: s} (every sagittal length and mass times s); default: the preset''s'
        oneOf:
          - {type: string}
          - type: object
            additionalProperties: false
            required: [scale]
            properties:
              scale: {type: number, minimum: 0.3, maximum: 2.0}
              name: {type: string}
              mass: {type: number, exclusiveMinimum: 0}
              l0: {type: array, items: {type: number, exclusiveMinimum: 0}, description: "one per muscle of reflexlib.muscles (Body checks the count)"}
      start:
        type: string
        default: auto
        description: >
          start mean of the searches and reference gait of the generated gaits: the paper's
          "normal", "short_body" or "double_delay"; the path of a parameter CSV (parameter,value);
          "search": found by rule start (reflexlib.start) into <results>/<condition>/start.csv
          before the chains; "auto" (default): the paper's start for the paper's bodies and delays
          (normal body x1 and x2 delays, short body x1, whatever the preset), "search" for any other
        anyOf:
          - {enum: [auto, search, normal, short_body, double_delay]}
          - {pattern: "\\.csv$"}
      delay_factor: {type: integer, minimum: 1, maximum: 8, description: "every delay times this (default: the preset's delays)"}
      cost:
        type: object
        additionalProperties: false
        description: "the cost weights (default: the preset's)"
        properties:
          alpha_c: {type: number, minimum: 0, default: 5000}
          alpha_v: {type: number, minimum: 0, default: 5}
          alpha_t: {type: number, minimum: 0, default: 1.0}
      seeds:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 0}
        default: [1, 2, 3]
      chains:
        type: object
        additionalProperties: false
        default: {up: [1.3, 2.0], down: [1.2, 0.4], step: 0.1}
        properties:
          up: {type: array, items: {$ref: "#/$defs/speed"}, minItems: 2, maxItems: 2, default: [1.3, 2.0]}
          down: {type: array, items: {$ref: "#/$defs/speed"}, minItems: 2, maxItems: 2, default: [1.2, 0.4]}
          step: {type: number, exclusiveMinimum: 0, default: 0.1, description: "must divide each span; at most 100 targets per chain"}
      target_scale:
        type: number
        exclusiveMinimum: 0
        description: >
          the chains search at target_scale × the targets of chains (absent: 1; the short body:
          0.8, the speeds its published search logs fit; docs/short_body_target.md); the published
          logs are compared at the unscaled target. No default is filled in, so that a condition
          without it validates to the same config as before the key existed (a committed run's
          config.json, reflexlib.study.checkout)
      gait_start_target:
        type: number
        exclusiveMinimum: 0
        description: >
          m/s, the target while this condition's generated gaits walk on the reference gait, in
          place of gait_protocol.start_target (absent: that; the short body: 1.0008, 0.8 × 1.251,
          docs/short_body_target.md "The generated gaits' start target"). No default is filled in,
          as for target_scale
      generations: {type: integer, minimum: 1, default: 300}
      popsize: {type: integer, minimum: 3, default: 20, description: "CMA-ES λ (reflexlib.search.MIN_POPSIZE)"}
      mu: {type: integer, minimum: 1, default: 10}
      sigma0: {type: number, exclusiveMinimum: 0, default: 0.1}
      trial_steps: {type: integer, minimum: 1, default: 5000}
      noise_start: {type: integer, minimum: 0, default: 1001, description: "first control step (0-based) with optimisation noise; the published code tests j > 1000"}
      A:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 1}
        default: [1, 10, 100, 10000, 1000000]
        description: PWLS weights; must include 1 (the baseline; reflexlib.study.condition checks it)
      M: {type: integer, minimum: 1, default: 125}
      degree:
        type: integer
        minimum: 0
        maximum: 12
        default: 6
        description: >
          polynomial degree of the modulators (at most the number of chain targets minus 1; given
          modulators must have it too)
      gait_targets:
        type: array
        minItems: 3
        items: {$ref: "#/$defs/gait_speed"}
        default: [0.75, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6]
      cot_range:
        type: array
        items: {$ref: "#/$defs/gait_speed"}
        minItems: 2
        maxItems: 2
        default: [0.7, 1.6]
        description: speed range of ∫CoT [v_min, v_max]
      max_miss:
        type: number
        exclusiveMinimum: 0
        default: 0.05
        description: >
          m/s; Fig 14 the paper's text's way (fig14_circuits_text.csv) leaves out of the CoT fits
          the gaits whose speed misses the target by more. No other fit does: the published Fig 10
          and 12 scripts fit every gait (docs/protocol.md §4)
      fig14_script:
        type: [object, "null"]
        additionalProperties: false
        default: null
        description: >
          Fig 14 the published script's way where it is known (the paper's own normal-1
          modulators: every variant without its 1.6 m/s gait, integrated over 0.7-1.6 m/s);
          null: the one rule of Figs 10, 12, 14 and 18 (reflexlib.analysis.POINT_RULE)
        properties:
          left_out: {type: array, items: {$ref: "#/$defs/gait_speed"}, description: "targets left out of every fit"}
          range: {type: array, items: {$ref: "#/$defs/gait_speed"}, minItems: 2, maxItems: 2, description: "[v_min, v_max] of ∫CoT"}
      substitution:
        type: [boolean, array]
        items: {type: string}
        default: true
        description: >
          the single-parameter substitutions (Figs 11–12): true runs all 56, false none, a list
          those of the parameters it names (reflexlib.physics.params.NAMES; run in the paper's
          order, each name once), e.g. a smaller study's
      modulators:
        type: object
        minProperties: 1
        additionalProperties: {type: string}
        description: >
          given modulators instead of a search: {A: CSV path} (e.g. the paper's published ones);
          the condition then skips chains and fitting, its A values are these keys, and it has
          one "dataset" (seeds: [1])
