# The paper's own published modulators (normal dataset 1, A = 1 and 10^6), analysed by the same
# rules and notebooks as ours: generated gaits, ∫CoT, substitutions, circuits, speed control,
# snapshots. Needs the files named under conditions.published.modulators in config.yaml.
#   snakemake --cores 2 --configfile profiles/published.yaml
results: results/published
run: [published]
figure_condition: published
# The transitions study (notebook 07) on the A = 1 modulator with config.yaml's grid: 6 transitions
# × 8 rates × 4 strategies × 5 start phases = 960 runs.
transitions:
  A: [1]
# Fig 14 as the published script computed normal 1 (docs/protocol.md §4): every variant fitted without
# its 1.6 m/s gait, integrated over 0.7-1.6 m/s; the text's way is beside it (fig14_circuits_text.csv).
conditions:
  published:
    fig14_script: {left_out: [1.6], range: [0.7, 1.6]}
