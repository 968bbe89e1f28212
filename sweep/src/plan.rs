//! The plan of a sweep, computed per run index rather than listed: draw d (grid point g,
//! sample s: d = g·samples + s) gives the same values to every mode, and run index
//! i = d·modes + m; shard `k/N` runs the indices with i mod N = k. Nothing grows with the
//! number of runs, and the count is checked against [`MAX_RUNS`] before any run.

use super::sample::{self, Param};
use super::spec::{MAX_RUNS, Spec};
use experiment::config::ModeEntry;

/// One planned run.
#[derive(Debug, Clone)]
pub struct Planned {
    /// The run index i = d·modes + m.
    pub index: u64,
    /// The draw d = g·samples + s, shared by every mode.
    pub draw: u64,
    /// The mode it runs in.
    pub mode: ModeEntry,
    /// The varied parameters' values, in spec order (in the variables' units).
    pub values: Vec<f64>,
}

/// The plan of a spec over `modes` with `params` (spec order), whole or one shard.
#[derive(Debug)]
pub struct Plan<'a> {
    spec: &'a Spec,
    params: &'a [Param],
    modes: &'a [ModeEntry],
    total: u64,
    /// (k, N): this plan's runs are the indices k, k + N, …; (0, 1) for the whole.
    shard: (u64, u64),
}

impl<'a> Plan<'a> {
    /// Refuses no mode and more runs than [`MAX_RUNS`] (counted without overflow).
    pub fn new(
        spec: &'a Spec,
        params: &'a [Param],
        modes: &'a [ModeEntry],
        shard: Option<(u64, u64)>,
    ) -> Result<Plan<'a>, String> {
        let at = |m: String| format!("sweep spec {}: {m}", spec.path.display());
        if modes.is_empty() {
            return Err(at("no mode to run".into()));
        }
        let total = spec
            .draws
            .checked_mul(modes.len() as u64)
            .filter(|&t| t <= MAX_RUNS)
            .ok_or_else(|| {
                at(format!(
                    "{} draws × {} modes is more than the limit of {MAX_RUNS} runs",
                    spec.draws,
                    modes.len()
                ))
            })?;
        Ok(Plan {
            spec,
            params,
            modes,
            total,
            shard: shard.unwrap_or((0, 1)),
        })
    }

    /// The runs of the whole sweep (every shard).
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The runs of this plan (its shard's).
    pub fn runs(&self) -> u64 {
        shard_len(self.total, self.shard)
    }

    /// The `k`-th run of this plan, `None` past its end.
    pub fn get(&self, k: u64) -> Option<Planned> {
        (k < self.runs()).then(|| self.run(self.shard.0 + k * self.shard.1))
    }

    /// Run `index` of the whole sweep.
    pub fn run(&self, index: u64) -> Planned {
        let m = self.modes.len() as u64;
        let draw = index / m;
        let grid = self.spec.grid_point(draw / self.spec.samples);
        Planned {
            index,
            draw,
            mode: self.modes[(index % m) as usize].clone(),
            values: sample::draw(self.params, &grid, self.spec.seed, draw),
        }
    }

    /// Per mode (in plan order), how many of this plan's runs it has.
    pub fn runs_per_mode(&self) -> Vec<u64> {
        runs_per_mode(self.total, self.modes.len(), Some(self.shard))
    }
}

/// The runs of shard (k, N) among `total`.
pub fn shard_len(total: u64, (k, n): (u64, u64)) -> u64 {
    if total <= k {
        0
    } else {
        (total - k - 1) / n + 1
    }
}

/// Per mode, how many of the `total` runs over `modes` modes shard `shard` has.
pub fn runs_per_mode(total: u64, modes: usize, shard: Option<(u64, u64)>) -> Vec<u64> {
    let mut counts = vec![0u64; modes];
    match shard {
        None | Some((0, 1)) => counts.fill(total / modes.max(1) as u64),
        Some((k, n)) => {
            // The shard's indices one by one: at most MAX_RUNS / N steps, nothing stored.
            let mut i = k;
            while i < total {
                counts[(i % modes as u64) as usize] += 1;
                i += n;
            }
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn spec(text: &str) -> Spec {
        Spec::from_toml(text, Path::new("/d/s.toml")).unwrap()
    }

    fn modes(labels: &[&str]) -> Vec<ModeEntry> {
        labels
            .iter()
            .enumerate()
            .map(|(k, l)| ModeEntry {
                label: l.to_string(),
                value: k as i64,
            })
            .collect()
    }

    const GRIDS: &str = "samples = 2\n[[vary]]\nname = \"p.a\"\ndist = \"grid\"\nvalues = [0.2, 0.3]\n\
                         [[vary]]\nname = \"p.b\"\ndist = \"grid\"\nvalues = [0.1, 0.12, 0.14]\n";

    #[test]
    fn each_run_follows_from_its_index() {
        // 2 × 3 grid points × 2 samples × 2 modes = 24 runs. Run 17: draw 8 (17 = 8·2 + 1,
        // mode pd), grid point 4 (8 = 4·2 + 0) = (a #1, b #1) = (0.3, 0.12).
        let s = spec(GRIDS);
        let m = modes(&["dob", "pd"]);
        let plan = Plan::new(&s, &[], &m, None).unwrap();
        assert_eq!((plan.total(), plan.runs()), (24, 24));
        let r = plan.run(17);
        assert_eq!((r.index, r.draw, r.mode.label.as_str()), (17, 8, "pd"));
        assert_eq!(s.grid_point(r.draw / s.samples), [0.3, 0.12]);
        assert!(plan.get(24).is_none());
        // Shard 1/5: runs 1, 6, 11, 16, 21; modes pd, dob, pd, dob, pd.
        let shard = Plan::new(&s, &[], &m, Some((1, 5))).unwrap();
        let idx: Vec<u64> = (0..shard.runs())
            .map(|k| shard.get(k).unwrap().index)
            .collect();
        assert_eq!(idx, [1, 6, 11, 16, 21]);
        assert!(shard.get(5).is_none());
        assert_eq!(shard.runs_per_mode(), [2, 3]);
        assert_eq!(plan.runs_per_mode(), [12, 12]);
        assert_eq!(shard_len(3, (5, 7)), 0);
    }

    #[test]
    fn modes_times_draws_past_the_limit_are_refused() {
        // 4·10^6 draws are within the limit; in 3 modes they are 1.2·10^7 runs.
        let s = spec("samples = 4000000");
        let m = modes(&["dob", "pd", "pid"]);
        let e = Plan::new(&s, &[], &m, None).unwrap_err();
        assert_eq!(
            e,
            "sweep spec /d/s.toml: 4000000 draws × 3 modes is more than the limit of 10000000 runs"
        );
        assert_eq!(
            Plan::new(&s, &[], &m[..2], None).unwrap().total(),
            8_000_000
        );
        assert!(Plan::new(&s, &[], &[], None).is_err());
    }
}
