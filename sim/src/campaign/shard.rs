//! Which runs a process does: `--shard I/N` (0-based I), else the Slurm job-array variables
//! `SLURM_ARRAY_TASK_ID` (minus `SLURM_ARRAY_TASK_MIN` when set) and `SLURM_ARRAY_TASK_COUNT`,
//! else Kubernetes' `JOB_COMPLETION_INDEX` with the count from `--shards` or the campaign's
//! `shards`; otherwise every run. Shard I of N takes the runs with `id % N == I` (round robin,
//! so every shard gets every controller and a similar mix of cases).

use super::CampaignError;

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based index.
    pub index: u64,
    /// Number of shards (>= 1).
    pub count: u64,
}

impl Default for Shard {
    fn default() -> Self {
        Self { index: 0, count: 1 }
    }
}

impl std::str::FromStr for Shard {
    type Err = CampaignError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || CampaignError::Usage(format!("--shard {s}: expected I/N with 0 <= I < N, e.g. 0/4"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<u64>().map_err(|_| bad())?,
            n.trim().parse::<u64>().map_err(|_| bad())?,
        );
        Shard::new(index, count).ok_or_else(bad)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// `index` of `count`, when `index < count`.
    pub fn new(index: u64, count: u64) -> Option<Self> {
        (index < count).then_some(Self { index, count })
    }

    /// True when run `id` belongs to this shard.
    pub fn owns(&self, id: u64) -> bool {
        id % self.count == self.index
    }

    /// The shard of this process: `given` (`--shard`), else the environment (`env` looks a
    /// variable up; pass `|k| std::env::var(k).ok()`), with `count` (`--shards`, else the
    /// campaign's `shards`) for a bare `JOB_COMPLETION_INDEX`.
    pub fn resolve(
        given: Option<Shard>,
        count: Option<u64>,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Shard, CampaignError> {
        if let Some(s) = given {
            return Ok(s);
        }
        let num = |key: &str| -> Result<Option<u64>, CampaignError> {
            env(key)
                .map(|v| {
                    v.trim()
                        .parse::<u64>()
                        .map_err(|_| CampaignError::Usage(format!("{key}={v}: not a non-negative integer")))
                })
                .transpose()
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let n = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                CampaignError::Usage("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not".into())
            })?;
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = id.checked_sub(min).ok_or_else(|| {
                CampaignError::Usage(format!("SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}"))
            })?;
            return Shard::new(index, n).ok_or_else(|| {
                CampaignError::Usage(format!(
                    "SLURM_ARRAY_TASK_ID={id} (index {index}) is not below SLURM_ARRAY_TASK_COUNT={n}; use a contiguous --array=0-{}",
                    n.saturating_sub(1)
                ))
            });
        }
        if let Some(index) = num("JOB_COMPLETION_INDEX")? {
            let n = count.ok_or_else(|| {
                CampaignError::Usage(
                    "JOB_COMPLETION_INDEX is set: give the shard count with --shards N or `shards` in the campaign"
                        .into(),
                )
            })?;
            return Shard::new(index, n).ok_or_else(|| {
                CampaignError::Usage(format!("JOB_COMPLETION_INDEX={index} is not below the shard count {n}"))
            });
        }
        Ok(Shard::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| vars.iter().find(|(n, _)| *n == k).map(|(_, v)| v.to_string())
    }

    #[test]
    fn shards_partition_the_runs() {
        let shards: Vec<Shard> = (0..4).map(|i| Shard::new(i, 4).unwrap()).collect();
        for id in 0..100 {
            assert_eq!(shards.iter().filter(|s| s.owns(id)).count(), 1);
        }
        assert_eq!("2/4".parse::<Shard>().unwrap(), shards[2]);
        for bad in ["4/4", "1", "a/2", "0/0", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn environment_of_slurm_and_kubernetes() {
        let none = env(&[]);
        assert_eq!(Shard::resolve(None, None, &none).unwrap(), Shard::default());
        let slurm = [("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "4")];
        assert_eq!(
            Shard::resolve(None, None, env(&slurm)).unwrap(),
            Shard::new(3, 4).unwrap()
        );
        let one_based = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ];
        assert_eq!(
            Shard::resolve(None, None, env(&one_based)).unwrap(),
            Shard::new(3, 4).unwrap()
        );
        let k8s = [("JOB_COMPLETION_INDEX", "1")];
        assert_eq!(
            Shard::resolve(None, Some(2), env(&k8s)).unwrap(),
            Shard::new(1, 2).unwrap()
        );
        let e = Shard::resolve(None, None, env(&k8s)).unwrap_err().to_string();
        assert!(e.contains("--shards"), "{e}");
        let e = Shard::resolve(None, Some(1), env(&k8s)).unwrap_err().to_string();
        assert!(e.contains("JOB_COMPLETION_INDEX=1"), "{e}");
        // The command line wins over the environment.
        let given = Shard::new(0, 2);
        assert_eq!(Shard::resolve(given, None, env(&slurm)).unwrap(), given.unwrap());
    }
}
