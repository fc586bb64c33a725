# Snakemake profile for a Slurm cluster: every job becomes one sbatch job.
#   scripts/pipeline.sh pipelines/voxelize-assets.yaml --profile pipelines/profiles/slurm
# The cluster shares the working folder (outputs, .snakemake/) and the
# viscell binary with the submitting machine. Adjust partition and limits;
# resources come from the rule (threads) and from default-resources.
cluster: >-
  sbatch --job-name=viscell-{rule} --cpus-per-task={threads} --mem={resources.mem_mb}M
  --time={resources.runtime} --output=slurm-logs/{rule}-%j.out --parsable
jobs: 64
default-resources:
  - mem_mb=4000
  - runtime=60
latency-wait: 60
keep-going: true
printshellcmds: true
