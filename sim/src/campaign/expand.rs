//! Expansion of a campaign into runs, and the draws and seeds of each run.
//!
//! Numbering: `case = grid_point * samples + sample` and `run = case * controllers + c`, where
//! the grid points enumerate the grids' Cartesian product (last axis fastest) and `c` indexes
//! `controllers`. Every controller flies the same case with the same draws and the same
//! scenario seed (common random numbers, so the controllers are compared on equal terms).
//!
//! Hash: SplitMix64's finaliser `mix(z) = z3` with `z1 = (z ^ z >> 30) * 0xbf58476d1ce4e5b9`,
//! `z2 = (z1 ^ z1 >> 27) * 0x94d049bb133111eb`, `z3 = z2 ^ z2 >> 31`, applied to
//! `z + 0x9e3779b97f4a7c15`, chained over the words: `h(a, b, ...) = mix(mix(a) ^ b) ...`.
//! - the case's scenario seed: `h(seed, case, 0x5eed) >> 11` (53 bits, exact as a double);
//! - a draw of axis `i` in case `case`: `u = (h(seed, case, i + 1) >> 11) / 2^53` in [0, 1);
//! - with `latin_hypercube`, the samples of one grid point are stratified per axis: sample `s`
//!   uses stratum `perm[s]` of a Fisher-Yates permutation of `0..samples` driven by
//!   `h(seed, grid_point, i + 1, 0x1a75, k)`, and `u = (perm[s] + u) / samples`.
//!
//! A run's values therefore depend on the campaign and the run id alone: any order, any shard
//! count, the same runs.

use std::sync::{Arc, Mutex, PoisonError};

use toml::Value;

use super::spec::{AxisKind, Campaign, override_of};
use crate::scenario::Override;

/// SplitMix64 finaliser of `z + golden gamma`.
pub fn splitmix64(z: u64) -> u64 {
    let mut z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The chained hash of the words.
pub fn hash(words: &[u64]) -> u64 {
    words.iter().fold(0, |h, &w| splitmix64(h ^ w))
}

/// A hash as a uniform number in [0, 1).
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// One run of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Run id (0-based).
    pub id: u64,
    /// Case id: the grid point and sample this run flies.
    pub case: u64,
    /// Index into the campaign's controllers.
    pub controller: usize,
    /// Scenario seed of the run.
    pub seed: u64,
    /// One value per axis, in axis order.
    pub values: Vec<Value>,
}

/// A campaign and its expansion.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The campaign.
    pub campaign: Campaign,
    grid_sizes: Vec<u64>,
    /// The Latin-hypercube strata of the grid point last asked for (one permutation per axis):
    /// runs come in id order, so one point's permutations serve all its samples and expanding
    /// a campaign is linear in its runs, not quadratic in its samples.
    strata: Arc<Mutex<Option<(u64, Strata)>>>,
}

/// One Latin-hypercube permutation of `0..samples` per axis, at one grid point.
type Strata = Arc<Vec<Vec<u64>>>;

impl Plan {
    /// Expands a checked campaign.
    pub fn new(campaign: Campaign) -> Self {
        let grid_sizes = campaign
            .axes
            .iter()
            .filter_map(|a| match &a.kind {
                AxisKind::Grid(v) => Some(v.len() as u64),
                _ => None,
            })
            .collect();
        Self {
            campaign,
            grid_sizes,
            strata: Arc::default(),
        }
    }

    /// The Latin-hypercube permutations of every axis at grid point `point`.
    fn strata_at(&self, point: u64) -> Strata {
        let mut slot = self.strata.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((p, perms)) = slot.as_ref()
            && *p == point
        {
            return Arc::clone(perms);
        }
        let c = &self.campaign;
        let perms: Strata = Arc::new(
            (0..c.axes.len())
                .map(|i| lhs_permutation(c.seed, point, i as u64 + 1, c.samples))
                .collect(),
        );
        *slot = Some((point, Arc::clone(&perms)));
        perms
    }

    /// Grid points (1 without grid axes).
    pub fn grid_points(&self) -> u64 {
        self.grid_sizes.iter().product()
    }

    /// Cases: grid points times samples.
    pub fn cases(&self) -> u64 {
        self.grid_points() * self.campaign.samples
    }

    /// Runs: cases times controllers.
    pub fn len(&self) -> u64 {
        self.cases() * self.campaign.controllers.len() as u64
    }

    /// True when the campaign has no runs (never, for a checked campaign).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Run `id` (< `len()`).
    pub fn run(&self, id: u64) -> RunSpec {
        let c = &self.campaign;
        let controllers = c.controllers.len() as u64;
        let case = id / controllers;
        let point = case / c.samples;
        let sample = case % c.samples;
        // Grid indices of `point`, last grid axis fastest.
        let mut rest = point;
        let mut grid_index = vec![0u64; self.grid_sizes.len()];
        for (slot, n) in grid_index.iter_mut().zip(&self.grid_sizes).rev() {
            *slot = rest % n;
            rest /= n;
        }
        let mut grid = grid_index.into_iter();
        let strata = c.latin_hypercube.then(|| self.strata_at(point));
        let values = c
            .axes
            .iter()
            .enumerate()
            .map(|(i, axis)| {
                let word = i as u64 + 1;
                let mut u = unit(hash(&[c.seed, case, word]));
                if let Some(strata) = strata.as_ref()
                    && !matches!(axis.kind, AxisKind::Grid(_))
                {
                    let stratum = strata[i][sample as usize];
                    u = (stratum as f64 + u) / c.samples as f64;
                }
                let clamp = |v: f64| axis.clamp.map_or(v, |[lo, hi]| v.clamp(lo, hi));
                match &axis.kind {
                    AxisKind::Grid(v) => v[grid.next().unwrap_or(0) as usize].clone(),
                    AxisKind::Choice(v) => v[((u * v.len() as f64) as usize).min(v.len() - 1)].clone(),
                    AxisKind::Uniform(lo, hi) => Value::Float(clamp(lo + u * (hi - lo))),
                    AxisKind::LogUniform(lo, hi) => Value::Float(clamp((lo.ln() + u * (hi.ln() - lo.ln())).exp())),
                    AxisKind::Normal(mean, std) => Value::Float(clamp(mean + std * inverse_normal_cdf(u))),
                }
            })
            .collect();
        RunSpec {
            id,
            case,
            controller: (id % controllers) as usize,
            seed: hash(&[c.seed, case, 0x5eed]) >> 11,
            values,
        }
    }

    /// The overrides that turn the base scenario into run `r`: the campaign's fixed ones, then
    /// the controller, the seed and the axis values.
    pub fn overrides(&self, r: &RunSpec) -> Vec<Override> {
        let c = &self.campaign;
        let mut o = c.set.clone();
        o.extend(override_of(
            "controller.kind",
            Value::String(c.controllers[r.controller].clone()),
        ));
        o.extend(override_of("seed", Value::Integer(r.seed as i64)));
        for (axis, v) in c.axes.iter().zip(&r.values) {
            o.extend(override_of(&axis.key, v.clone()));
        }
        o
    }
}

/// The Latin-hypercube strata of one axis at one grid point: a permutation of `0..n`.
fn lhs_permutation(seed: u64, point: u64, word: u64, n: u64) -> Vec<u64> {
    let mut perm: Vec<u64> = (0..n).collect();
    for k in (1..n).rev() {
        let j = hash(&[seed, point, word, 0x1a75, k]) % (k + 1);
        perm.swap(k as usize, j as usize);
    }
    perm
}

/// The standard normal quantile of `p` in (0, 1) (Acklam's rational approximation, relative
/// error below 1.2e-9); `p = 0` maps to the quantile of 2^-54.
pub fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(f64::EPSILON / 4.0, 1.0 - f64::EPSILON / 4.0);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Plan {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/campaigns");
        Plan::new(
            super::super::spec::load_str(
                text,
                &dir.join("t.toml"),
                &quadsim_controllers::registry::Registry::default(),
            )
            .unwrap(),
        )
    }

    const TEXT: &str = r#"
seed = 7
scenario = "paper_fault_free"
samples = 3
controllers = ["proposed", "baseline"]
[[axes]]
key = "duration"
grid = [1.0, 2.0]
[[axes]]
key = "initial.position_m"
choice = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]
[[axes]]
key = "disturbance.start_s"
normal = [1.0, 0.3]
clamp = [0.0, 5.0]
"#;

    #[test]
    fn numbering_pairs_controllers_on_the_same_draws() {
        let p = plan(TEXT);
        assert_eq!((p.grid_points(), p.cases(), p.len()), (2, 6, 12));
        for id in (0..12).step_by(2) {
            let (a, b) = (p.run(id), p.run(id + 1));
            assert_eq!((a.controller, b.controller), (0, 1));
            assert_eq!((a.case, a.seed, &a.values), (b.case, b.seed, &b.values));
        }
        // Cases 0..3 sit on the first grid value, 3..6 on the second.
        assert_eq!(p.run(0).values[0], Value::Float(1.0));
        assert_eq!(p.run(6).values[0], Value::Float(2.0));
        // Seeds differ between cases.
        let seeds: std::collections::BTreeSet<u64> = (0..6).map(|c| p.run(2 * c).seed).collect();
        assert_eq!(seeds.len(), 6);
        assert!(seeds.iter().all(|s| *s < 1u64 << 53));
    }

    #[test]
    fn a_run_depends_on_the_seed_and_id_only() {
        let p = plan(TEXT);
        let q = plan(TEXT);
        let forward: Vec<RunSpec> = (0..p.len()).map(|i| p.run(i)).collect();
        let backward: Vec<RunSpec> = (0..q.len()).rev().map(|i| q.run(i)).collect();
        assert!(forward.iter().eq(backward.iter().rev()));
        let other = plan(&TEXT.replace("seed = 7", "seed = 8"));
        assert_ne!(other.run(0).values, p.run(0).values);
        // The scenario seed of every run follows the campaign's seed too.
        assert!((0..p.len()).all(|i| other.run(i).seed != p.run(i).seed));
    }

    #[test]
    fn latin_hypercube_puts_one_sample_in_each_stratum() {
        let n = 20;
        let text = format!(
            "seed = 3\nscenario = \"paper_fault_free\"\nsamples = {n}\nlatin_hypercube = true\ncontrollers = [\"proposed\"]\n[[axes]]\nkey = \"duration\"\nuniform = [1.0, 3.0]\n"
        );
        let p = plan(&text);
        let mut strata: Vec<u64> = (0..n)
            .map(|i| ((p.run(i).values[0].as_float().unwrap() - 1.0) / 2.0 * n as f64) as u64)
            .collect();
        strata.sort();
        assert_eq!(strata, (0..n).collect::<Vec<_>>());
    }

    #[test]
    fn uniform_draws_fill_their_range_and_normal_quantiles_are_right() {
        // 10,000 uniform draws: mean 1/2 within 5 standard errors (sigma = 1/sqrt(12 n)).
        let n = 10_000u64;
        let mean = (0..n).map(|c| unit(hash(&[1, c, 1]))).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 5.0 / (12.0 * n as f64).sqrt(), "{mean}");
        for (p, z) in [
            (0.5, 0.0),
            (0.975, 1.959_963_984_540_054),
            (0.001, -3.090_232_306_167_813_5),
        ] {
            assert!((inverse_normal_cdf(p) - z).abs() < 1e-8 * z.abs().max(1.0), "{p}");
        }
    }
}
