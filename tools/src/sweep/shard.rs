//! Which shard of a sweep this process runs: `--shard I/N`, or `--shard auto`, which reads the
//! index and count that a cluster scheduler puts in the environment.
//!
//! `auto` looks, in this order, for
//! 1. `TWIN_SHARD_INDEX` and `TWIN_SHARD_COUNT`, set by hand or by a CI matrix (GitHub Actions:
//!    `${{ strategy.job-index }}` and `${{ strategy.job-total }}`);
//! 2. a Slurm job array: `SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`, and
//!    `SLURM_ARRAY_TASK_MIN` / `SLURM_ARRAY_TASK_STEP` when present, so `--array=1-8` or
//!    `--array=0-30:10` work too: I = (ID − MIN) / STEP;
//! 3. a Kubernetes Indexed Job: `JOB_COMPLETION_INDEX`, with the count from `TWIN_SHARD_COUNT`
//!    (Kubernetes does not export `completions`, so the Job spec sets it).
//!
//! The first provider whose index variable is set is used; a missing count, a value that is not
//! a non-negative integer, or an index out of range is an error naming the variable.

use std::fmt;

/// Explicit index (CI matrices, by hand).
pub const TWIN_SHARD_INDEX: &str = "TWIN_SHARD_INDEX";
/// Shard count for `TWIN_SHARD_INDEX` and for Kubernetes.
pub const TWIN_SHARD_COUNT: &str = "TWIN_SHARD_COUNT";
/// Slurm job-array task id.
pub const SLURM_ID: &str = "SLURM_ARRAY_TASK_ID";
/// Slurm job-array task count.
pub const SLURM_COUNT: &str = "SLURM_ARRAY_TASK_COUNT";
/// Slurm job-array lowest task id.
pub const SLURM_MIN: &str = "SLURM_ARRAY_TASK_MIN";
/// Slurm job-array id step.
pub const SLURM_STEP: &str = "SLURM_ARRAY_TASK_STEP";
/// Kubernetes Indexed Job completion index.
pub const K8S_INDEX: &str = "JOB_COMPLETION_INDEX";

/// Shard `index` of `count`: the runs whose index mod `count` is `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0 ≤ index < count.
    pub index: usize,
    /// Number of shards, ≥ 1.
    pub count: usize,
    /// Where the numbers came from.
    pub source: ShardSource,
}

/// Where a [`Shard`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSource {
    /// No `--shard`: the whole sweep.
    Whole,
    /// `--shard I/N`.
    Explicit,
    /// `TWIN_SHARD_INDEX` / `TWIN_SHARD_COUNT`.
    TwinEnv,
    /// A Slurm job array.
    Slurm,
    /// A Kubernetes Indexed Job.
    Kubernetes,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let from = match self.source {
            ShardSource::Whole => "the whole sweep",
            ShardSource::Explicit => "--shard",
            ShardSource::TwinEnv => "TWIN_SHARD_INDEX/TWIN_SHARD_COUNT",
            ShardSource::Slurm => "the Slurm job array",
            ShardSource::Kubernetes => "the Kubernetes Indexed Job",
        };
        write!(f, "shard {}/{} ({from})", self.index, self.count)
    }
}

/// Why a shard could not be determined.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// `--shard` is neither `I/N` nor `auto`.
    #[error("--shard {0:?}: expected I/N (e.g. 0/4) or auto")]
    Syntax(String),
    /// A part of `I/N` is not a non-negative integer.
    #[error("--shard {given:?}: {part} {value:?} is not a non-negative integer")]
    BadNumber {
        /// The whole argument.
        given: String,
        /// `I` or `N`.
        part: &'static str,
        /// The offending text.
        value: String,
    },
    /// `--shard auto` found no index variable.
    #[error(
        "--shard auto: none of {TWIN_SHARD_INDEX} (with {TWIN_SHARD_COUNT}), {SLURM_ID} (Slurm job \
         array) or {K8S_INDEX} (Kubernetes Indexed Job, with {TWIN_SHARD_COUNT}) is set"
    )]
    NoEnvironment,
    /// The index variable is set but its companion count is not.
    #[error("--shard auto: {index_var} is set but {count_var} is not ({hint})")]
    MissingCount {
        /// The index variable found.
        index_var: &'static str,
        /// The count variable needed.
        count_var: &'static str,
        /// How to set it.
        hint: &'static str,
    },
    /// A variable is not a non-negative integer.
    #[error("--shard auto: {var}={value:?} is not a non-negative integer")]
    BadVar {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
    },
    /// A Slurm task id off the array's MIN + k·STEP grid (an id list such as `--array=1,4,9`).
    #[error(
        "--shard auto: {SLURM_ID}={id} is not {SLURM_MIN} {min} plus a multiple of {SLURM_STEP} \
         {step}; submit a range such as --array=0-7 or --array=0-70:10"
    )]
    SlurmOffGrid {
        /// `SLURM_ARRAY_TASK_ID`.
        id: i128,
        /// `SLURM_ARRAY_TASK_MIN` (0 when unset).
        min: i128,
        /// `SLURM_ARRAY_TASK_STEP` (1 when unset).
        step: i128,
    },
    /// Index and count do not make a shard.
    #[error("{what}: shard {index} of {count} is out of range (need 0 ≤ I < N, N ≥ 1)")]
    OutOfRange {
        /// The argument or the variables the numbers came from.
        what: String,
        /// Index found.
        index: i128,
        /// Count found.
        count: i128,
    },
}

impl Shard {
    /// The whole sweep, shard 0 of 1.
    pub const WHOLE: Shard = Shard {
        index: 0,
        count: 1,
        source: ShardSource::Whole,
    };

    /// `(index, count)`, as [`crate::sweep::SweepOptions::shard`] takes it.
    pub fn pair(self) -> (usize, usize) {
        (self.index, self.count)
    }

    /// Parses a `--shard` argument, reading the process environment for `auto`.
    pub fn parse(arg: &str) -> Result<Shard, ShardError> {
        Self::parse_with(arg, |k| {
            std::env::var_os(k).map(|v| v.to_string_lossy().into_owned())
        })
    }

    /// Parses a `--shard` argument, looking variables up with `env` for `auto`.
    pub fn parse_with(
        arg: &str,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Shard, ShardError> {
        if arg.trim() == "auto" {
            return Self::from_env_with(env);
        }
        let (i, n) = arg
            .split_once('/')
            .ok_or_else(|| ShardError::Syntax(arg.to_string()))?;
        let num = |part, v: &str| {
            v.trim()
                .parse::<usize>()
                .map_err(|_| ShardError::BadNumber {
                    given: arg.to_string(),
                    part,
                    value: v.to_string(),
                })
        };
        let (index, count) = (num("I", i)?, num("N", n)?);
        checked(format!("--shard {arg}"), index as i128, count as i128).map(|(index, count)| {
            Shard {
                index,
                count,
                source: ShardSource::Explicit,
            }
        })
    }

    /// The shard the environment names (`--shard auto`), looking variables up with `env`.
    pub fn from_env_with(env: impl Fn(&str) -> Option<String>) -> Result<Shard, ShardError> {
        let var = |name: &'static str| -> Result<Option<i128>, ShardError> {
            env(name)
                .map(|v| {
                    v.trim()
                        .parse::<u64>()
                        .map(i128::from)
                        .map_err(|_| ShardError::BadVar {
                            var: name,
                            value: v.clone(),
                        })
                })
                .transpose()
        };
        let need = |index_var, count_var, hint| -> Result<i128, ShardError> {
            var(count_var)?.ok_or(ShardError::MissingCount {
                index_var,
                count_var,
                hint,
            })
        };
        let (what, index, count, source) = if let Some(i) = var(TWIN_SHARD_INDEX)? {
            let n = need(
                TWIN_SHARD_INDEX,
                TWIN_SHARD_COUNT,
                "set it to the number of shards, e.g. ${{ strategy.job-total }}",
            )?;
            let what = format!("{TWIN_SHARD_INDEX}={i}, {TWIN_SHARD_COUNT}={n}");
            (what, i, n, ShardSource::TwinEnv)
        } else if let Some(id) = var(SLURM_ID)? {
            let n = need(SLURM_ID, SLURM_COUNT, "submit with sbatch --array")?;
            let min = var(SLURM_MIN)?.unwrap_or(0);
            let step = var(SLURM_STEP)?.unwrap_or(1);
            if step == 0 || (id - min) % step != 0 {
                return Err(ShardError::SlurmOffGrid { id, min, step });
            }
            let what = format!("{SLURM_ID}={id}, {SLURM_MIN}={min}, {SLURM_COUNT}={n}");
            (what, (id - min) / step, n, ShardSource::Slurm)
        } else if let Some(i) = var(K8S_INDEX)? {
            let n = need(
                K8S_INDEX,
                TWIN_SHARD_COUNT,
                "set it in the Job's env to spec.completions",
            )?;
            let what = format!("{K8S_INDEX}={i}, {TWIN_SHARD_COUNT}={n}");
            (what, i, n, ShardSource::Kubernetes)
        } else {
            return Err(ShardError::NoEnvironment);
        };
        let (index, count) = checked(format!("--shard auto ({what})"), index, count)?;
        Ok(Shard {
            index,
            count,
            source,
        })
    }
}

fn checked(what: String, index: i128, count: i128) -> Result<(usize, usize), ShardError> {
    let out = || ShardError::OutOfRange {
        what: what.clone(),
        index,
        count,
    };
    if count < 1 || index < 0 || index >= count {
        return Err(out());
    }
    Ok((
        usize::try_from(index).map_err(|_| out())?,
        usize::try_from(count).map_err(|_| out())?,
    ))
}

#[cfg(test)]
#[path = "shard_tests.rs"]
mod tests;
