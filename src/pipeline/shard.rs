//! Splitting a render over a cluster: shard `I` of `N` renders one contiguous piece of the
//! frame range ([`shard_range`]); the pieces of `0..N` cover the range once, in order, with
//! sizes that differ by at most one frame.
//!
//! A shard is named on the command line as `I/N` or `auto` ([`ShardSpec`]); `auto` reads
//! the index (and the count) from the environment the scheduler gives the job
//! ([`ShardSpec::resolve`]):
//!
//! | scheduler | index | count |
//! |---|---|---|
//! | any (a CI matrix, a script) | `STRIDER_SHARD_INDEX` | `STRIDER_SHARD_COUNT` |
//! | Slurm job array | `SLURM_ARRAY_TASK_ID` (minus `SLURM_ARRAY_TASK_MIN`, over `SLURM_ARRAY_TASK_STEP`) | `SLURM_ARRAY_TASK_COUNT` |
//! | Kubernetes Indexed Job | `JOB_COMPLETION_INDEX` | `STRIDER_SHARD_COUNT` (set in the manifest) |
//!
//! The first that is set wins, in this order; `STRIDER_SHARD_COUNT`, when set, is the
//! count for all of them.

use std::ops::Range;

/// Environment variable giving the shard index to `--shard auto` (a CI matrix sets it).
pub const ENV_INDEX: &str = "STRIDER_SHARD_INDEX";
/// Environment variable giving the shard count to `--shard auto` (needed for a Kubernetes
/// Indexed Job, which only gives the index).
pub const ENV_COUNT: &str = "STRIDER_SHARD_COUNT";
/// Kubernetes Indexed Job: the pod's completion index.
pub const ENV_K8S_INDEX: &str = "JOB_COMPLETION_INDEX";
/// Slurm job array: the task's id.
pub const ENV_SLURM_ID: &str = "SLURM_ARRAY_TASK_ID";
/// Slurm job array: the number of tasks.
pub const ENV_SLURM_COUNT: &str = "SLURM_ARRAY_TASK_COUNT";
/// Slurm job array: the lowest task id.
pub const ENV_SLURM_MIN: &str = "SLURM_ARRAY_TASK_MIN";
/// Slurm job array: the step between task ids.
pub const ENV_SLURM_STEP: &str = "SLURM_ARRAY_TASK_STEP";

/// Why a shard cannot be formed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// `N` is 0.
    #[error("--shard {index}/0: the shard count must be at least 1")]
    ZeroCount {
        /// The index given.
        index: usize,
    },
    /// `I` is not in `0..N`.
    #[error("--shard {index}/{count}: the shard index must be in 0..{count} (0 to {})", .count - 1)]
    IndexOutOfRange {
        /// The index given.
        index: usize,
        /// The count given.
        count: usize,
    },
    /// More shards than frames: some shard would have nothing to render.
    #[error("--shard {index}/{count}: {count} shards for {frames} frame(s) ({start}..{end}); the shard count must be at most the frame count")]
    TooManyShards {
        /// The index given.
        index: usize,
        /// The count given.
        count: usize,
        /// Frames in the range.
        frames: usize,
        /// First frame of the range.
        start: usize,
        /// End of the range (exclusive).
        end: usize,
    },
    /// The `--shard` value is not `I/N` or `auto`.
    #[error("--shard `{0}`: expected I/N (shard I of N, I from 0 to N-1, e.g. 0/4) or auto")]
    Syntax(String),
    /// `--shard auto` found no index in the environment.
    #[error("--shard auto: no shard index in the environment; set {ENV_INDEX} (and {ENV_COUNT}), or run as a Slurm array task ({ENV_SLURM_ID}, {ENV_SLURM_COUNT}) or a Kubernetes Indexed Job pod ({ENV_K8S_INDEX}, with {ENV_COUNT})")]
    NoIndex,
    /// `--shard auto` found an index but no count.
    #[error(
        "--shard auto: {from} gives the shard index but nothing gives the count; set {ENV_COUNT}"
    )]
    NoCount {
        /// The variable the index came from.
        from: &'static str,
    },
    /// An environment variable holds something that is not a whole number in range.
    #[error("--shard auto: {name}=`{value}` is not {what}")]
    BadVariable {
        /// The variable.
        name: &'static str,
        /// Its value.
        value: String,
        /// What it should be.
        what: &'static str,
    },
}

/// Shard `index` of `count` of `frames`: a contiguous piece. The pieces for `0..count`
/// are contiguous, cover `frames` exactly once in order, and have
/// `frames.len() / count` or one more frame (the first `frames.len() % count` shards are
/// the longer ones). Indices are frame numbers.
///
/// Errors: `count` 0, `index` not below `count`, or `count` larger than the number of
/// frames (a shard would be empty).
pub fn shard_range(
    frames: Range<usize>,
    index: usize,
    count: usize,
) -> Result<Range<usize>, ShardError> {
    if count == 0 {
        return Err(ShardError::ZeroCount { index });
    }
    if index >= count {
        return Err(ShardError::IndexOutOfRange { index, count });
    }
    let len = frames.end.saturating_sub(frames.start);
    if count > len {
        return Err(ShardError::TooManyShards {
            index,
            count,
            frames: len,
            start: frames.start,
            end: frames.end,
        });
    }
    let (q, r) = (len / count, len % count);
    let start = |i: usize| frames.start + i * q + i.min(r);
    Ok(start(index)..start(index + 1))
}

/// All `count` shards of `frames`, in order ([`shard_range`] for each index).
pub fn shard_ranges(frames: Range<usize>, count: usize) -> Result<Vec<Range<usize>>, ShardError> {
    if count == 0 {
        return Err(ShardError::ZeroCount { index: 0 });
    }
    (0..count)
        .map(|i| shard_range(frames.clone(), i, count))
        .collect()
}

/// A `--shard` value: `I/N` or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSpec {
    /// Shard `index` of `count`.
    Fixed {
        /// 0-based index.
        index: usize,
        /// Number of shards.
        count: usize,
    },
    /// From the environment (see the module documentation).
    Auto,
}

impl std::str::FromStr for ShardSpec {
    type Err = ShardError;

    /// Parses `I/N` (whole numbers, `I` below `N`) or `auto`.
    fn from_str(s: &str) -> Result<ShardSpec, ShardError> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("auto") {
            return Ok(ShardSpec::Auto);
        }
        let num = |x: &str| -> Result<usize, ShardError> {
            let x = x.trim();
            if x.is_empty() || !x.bytes().all(|b| b.is_ascii_digit()) {
                return Err(ShardError::Syntax(s.to_string()));
            }
            x.parse().map_err(|_| ShardError::Syntax(s.to_string()))
        };
        let (i, n) = t
            .split_once('/')
            .ok_or_else(|| ShardError::Syntax(s.to_string()))?;
        let (index, count) = (num(i)?, num(n)?);
        if count == 0 {
            return Err(ShardError::ZeroCount { index });
        }
        if index >= count {
            return Err(ShardError::IndexOutOfRange { index, count });
        }
        Ok(ShardSpec::Fixed { index, count })
    }
}

impl ShardSpec {
    /// The (index, count) of this shard; for `auto`, read through `env` (a variable's
    /// value, or `None` when unset: `|k| std::env::var(k).ok()` for the process's own).
    pub fn resolve(
        &self,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<(usize, usize), ShardError> {
        let (index, count) = match *self {
            ShardSpec::Fixed { index, count } => (index, count),
            ShardSpec::Auto => auto(&env)?,
        };
        if count == 0 {
            return Err(ShardError::ZeroCount { index });
        }
        if index >= count {
            return Err(ShardError::IndexOutOfRange { index, count });
        }
        Ok((index, count))
    }
}

fn auto(env: &dyn Fn(&str) -> Option<String>) -> Result<(usize, usize), ShardError> {
    let var = |name: &'static str, what: &'static str| -> Result<Option<usize>, ShardError> {
        let Some(value) = env(name).filter(|v| !v.trim().is_empty()) else {
            return Ok(None);
        };
        match value.trim().parse::<usize>() {
            Ok(v) => Ok(Some(v)),
            Err(_) => Err(ShardError::BadVariable { name, value, what }),
        }
    };
    let count = var(ENV_COUNT, "a whole number of shards ≥ 1")?;
    if let Some(index) = var(ENV_INDEX, "a whole number ≥ 0")? {
        let count = count.ok_or(ShardError::NoCount { from: ENV_INDEX })?;
        return Ok((index, count));
    }
    if let Some(id) = var(ENV_SLURM_ID, "a whole number ≥ 0")? {
        let min = var(ENV_SLURM_MIN, "a whole number ≥ 0")?.unwrap_or(0);
        let step = var(ENV_SLURM_STEP, "a whole number ≥ 1")?.unwrap_or(1);
        let bad = |name, value: usize, what| ShardError::BadVariable {
            name,
            value: value.to_string(),
            what,
        };
        if step == 0 {
            return Err(bad(ENV_SLURM_STEP, 0, "a whole number ≥ 1"));
        }
        if id < min || (id - min) % step != 0 {
            return Err(bad(
                ENV_SLURM_ID,
                id,
                "a task id of the array (SLURM_ARRAY_TASK_MIN + k·SLURM_ARRAY_TASK_STEP)",
            ));
        }
        let count = match count {
            Some(c) => c,
            None => var(ENV_SLURM_COUNT, "a whole number of tasks ≥ 1")?
                .ok_or(ShardError::NoCount { from: ENV_SLURM_ID })?,
        };
        return Ok(((id - min) / step, count));
    }
    if let Some(index) = var(ENV_K8S_INDEX, "a whole number ≥ 0")? {
        let count = count.ok_or(ShardError::NoCount {
            from: ENV_K8S_INDEX,
        })?;
        return Ok((index, count));
    }
    Err(ShardError::NoIndex)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn ten_frames_in_three_shards() {
        let r: Vec<_> = (0..3).map(|i| shard_range(5..15, i, 3).unwrap()).collect();
        assert_eq!(r, vec![5..9, 9..12, 12..15]);
        assert_eq!(shard_ranges(5..15, 3).unwrap(), r);
        assert_eq!(shard_range(0..4, 3, 4), Ok(3..4));
    }

    #[test]
    fn bad_shards_say_what_is_wrong() {
        let msg = |e: ShardError| e.to_string();
        assert!(msg(shard_range(0..10, 3, 3).unwrap_err()).contains("must be in 0..3"));
        assert!(msg(shard_range(0..10, 0, 0).unwrap_err()).contains("at least 1"));
        assert!(msg(shard_range(0..3, 0, 4).unwrap_err())
            .contains("4 shards for 3 frame(s) (0..3); the shard count must be at most"));
        assert!(matches!(
            "3/3".parse::<ShardSpec>(),
            Err(ShardError::IndexOutOfRange { .. })
        ));
        assert!(matches!(
            "x/3".parse::<ShardSpec>(),
            Err(ShardError::Syntax(_))
        ));
        assert!(matches!(
            "-1/3".parse::<ShardSpec>(),
            Err(ShardError::Syntax(_))
        ));
        assert!(matches!(
            "2".parse::<ShardSpec>(),
            Err(ShardError::Syntax(_))
        ));
        assert_eq!("2/3".parse(), Ok(ShardSpec::Fixed { index: 2, count: 3 }));
        assert_eq!(" AUTO ".parse(), Ok(ShardSpec::Auto));
    }

    #[test]
    fn auto_reads_each_scheduler() {
        let a = ShardSpec::Auto;
        assert_eq!(a.resolve(env(&[])), Err(ShardError::NoIndex));
        assert_eq!(
            a.resolve(env(&[(ENV_INDEX, "2"), (ENV_COUNT, "5")])),
            Ok((2, 5))
        );
        assert_eq!(
            a.resolve(env(&[(ENV_INDEX, "2")])),
            Err(ShardError::NoCount { from: ENV_INDEX })
        );
        assert_eq!(
            a.resolve(env(&[(ENV_K8S_INDEX, "3"), (ENV_COUNT, "4")])),
            Ok((3, 4))
        );
        assert_eq!(
            a.resolve(env(&[(ENV_K8S_INDEX, "3")])),
            Err(ShardError::NoCount {
                from: ENV_K8S_INDEX
            })
        );
        assert_eq!(
            a.resolve(env(&[(ENV_SLURM_ID, "1"), (ENV_SLURM_COUNT, "7")])),
            Ok((1, 7))
        );
        // An array 10-30:10 has tasks 10, 20, 30: shards 0, 1, 2.
        let stepped = [
            (ENV_SLURM_ID, "20"),
            (ENV_SLURM_MIN, "10"),
            (ENV_SLURM_STEP, "10"),
            (ENV_SLURM_COUNT, "3"),
        ];
        assert_eq!(a.resolve(env(&stepped)), Ok((1, 3)));
        assert_eq!(
            a.resolve(env(&[(ENV_K8S_INDEX, "4"), (ENV_COUNT, "4")])),
            Err(ShardError::IndexOutOfRange { index: 4, count: 4 })
        );
        let e = a
            .resolve(env(&[(ENV_SLURM_ID, "x"), (ENV_SLURM_COUNT, "7")]))
            .unwrap_err();
        assert!(e.to_string().contains("SLURM_ARRAY_TASK_ID=`x`"), "{e}");
    }
}
