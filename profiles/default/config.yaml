# The workflow profile Snakemake reads by itself (profiles/default/ next to the Snakefile; skip it
# with --workflow-profile none). A run stopped with Ctrl-C or killed leaves its running jobs marked
# incomplete; with rerun-incomplete the plain rerun deletes their partial outputs and runs them
# again, and a chain then resumes from its checkpoint (its dataset, parts and checkpoint are kept).
rerun-incomplete: true
