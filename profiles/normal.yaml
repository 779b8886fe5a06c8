# The paper's normal condition alone: its three datasets, their modulators, gaits,
# substitutions, circuits, speed control, every normal figure and REPORT.md, into results/ as the
# full study does, before the robustness conditions' chains have run (the report's robustness
# part then says "not yet run"). Merged over config.yaml:
#   snakemake --cores 2 --configfile profiles/normal.yaml
run: [normal]
