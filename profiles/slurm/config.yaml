# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm):
#   snakemake --profile profiles/slurm                 # add --configfile profiles/quick.yaml etc.
# Each chain and each gait sweep becomes a job; set your partition/account below.
executor: slurm
jobs: 100
latency-wait: 60
retries: 1                       # a chain that hit its time limit resumes from its checkpoint
# Job states from squeue: the plugin (2.8.0) reads sacct's "CANCELLED by <uid>" as still running,
# so a job cancelled with scancel (or by an administrator) would stall the workflow for ever.
slurm-status-command: squeue
default-resources:
  slurm_partition: "compute"     # your partition
  slurm_account: ""              # your account, if the cluster needs one
  runtime: 60                    # minutes
  mem_mb: 4000
  cpus_per_task: 1
set-threads:
  chain: 8                       # worker processes of one chain
  gaits: 8
set-resources:
  chain:
    cpus_per_task: 8
    runtime: 1440                # minutes; see docs/cluster.md for measured trials per second
    mem_mb: 8000
  gaits:
    cpus_per_task: 8
    runtime: 240
