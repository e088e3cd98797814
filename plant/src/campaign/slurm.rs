//! `plant campaign slurm FILE --shards N --out DIR`: the scripts that fly a campaign on a
//! Slurm cluster, one shard per task of a job array, then merge.
//!
//! Written to `DIR/slurm/`: `campaign.sbatch` (the array, `--array=1-N`: task K runs
//! `plant campaign run FILE --shard K/N --out DIR`, K = `$SLURM_ARRAY_TASK_ID`, 1-based as
//! `--shard` is), `merge.sbatch` (`plant campaign merge DIR`) and `submit.sh`, which submits
//! the array with `sbatch --parsable`, takes the job id from its answer (`id` or
//! `id;cluster`) and submits the merge with `--dependency=afterok:<id>`: it starts once every
//! task ended well, and never if one failed. Paths are absolute (the plant binary that
//! wrote the scripts, the campaign file, DIR), so the scripts run from any directory of a
//! node that sees the same file system. A task re-flown (requeued after a node failure or a
//! preemption) goes on with its own shard where it stopped (`--resume`: the runs it finished
//! are kept); a shard directory of another campaign is refused, never overwritten.

use std::path::Path;

/// The three scripts.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmScripts {
    /// `campaign.sbatch`: the job array.
    pub array: String,
    /// `merge.sbatch`: the merge job.
    pub merge: String,
    /// `submit.sh`: submits both, the merge after the array.
    pub submit: String,
}

/// `s` quoted for a POSIX shell (single quotes; a single quote as `'\''`).
pub fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The scripts for `shards` shards of the campaign `file`, flown by `plant` with `jobs` runs at
/// once per task, results in `dir` (all paths absolute).
pub fn slurm_scripts(
    plant: &Path,
    file: &Path,
    dir: &Path,
    shards: u64,
    jobs: u16,
    name: &str,
) -> SlurmScripts {
    let q = |p: &Path| shell_quote(&p.display().to_string());
    let logs = dir.join("slurm");
    let array = format!(
        "#!/bin/bash\n\
         # Campaign {file} as {shards} shards, one per array task (plant campaign slurm).\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array=1-{shards}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={jobs}\n\
         #SBATCH --output={logs}/shard-%a.out\n\
         set -euo pipefail\n\
         exec {plant} campaign run {qfile} --shard \"${{SLURM_ARRAY_TASK_ID}}/{shards}\" --out {qdir} --jobs {jobs} --resume\n",
        file = file.display(),
        logs = logs.display(),
        plant = q(plant),
        qfile = q(file),
        qdir = q(dir),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # Merge of the {shards} shards of campaign {file} (plant campaign slurm).\n\
         #SBATCH --job-name={name}-merge\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={logs}/merge.out\n\
         set -euo pipefail\n\
         exec {plant} campaign merge {qdir}\n",
        file = file.display(),
        logs = logs.display(),
        plant = q(plant),
        qdir = q(dir),
    );
    let submit = format!(
        "#!/bin/sh\n\
         # Submits the {shards}-task array of campaign {file}, then its merge once every task\n\
         # ended well (plant campaign slurm).\n\
         set -eu\n\
         mkdir -p {qlogs}\n\
         answer=$(sbatch --parsable {qarray})\n\
         array_id=${{answer%%;*}}\n\
         case $array_id in\n\
         \x20   ''|*[!0-9]*) echo \"submit.sh: sbatch gave no job id: $answer\" >&2; exit 1 ;;\n\
         esac\n\
         answer=$(sbatch --parsable --dependency=afterok:\"$array_id\" {qmerge})\n\
         merge_id=${{answer%%;*}}\n\
         echo \"array job $array_id ({shards} shards), merge job $merge_id: \"{qcsv}\" and \"{qjson}\n",
        file = file.display(),
        qlogs = q(&logs),
        qarray = q(&logs.join("campaign.sbatch")),
        qmerge = q(&logs.join("merge.sbatch")),
        qcsv = q(&dir.join(super::row::RUNS_CSV)),
        qjson = q(&dir.join("campaign.json")),
    );
    SlurmScripts {
        array,
        merge,
        submit,
    }
}
