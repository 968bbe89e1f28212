//! Drawing the varied parameters: each run's values come from (seed, draw index) alone, on a
//! ChaCha stream of its own, so a run is reproduced without the runs before it and a shard
//! draws exactly what a single process would.

use super::spec::{Dist, Varied};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal, Uniform};

/// One varied parameter with its base value and declared range.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// How the spec varies it.
    pub varied: Varied,
    /// The value without variation: the experiment's start value, else the model's.
    pub base: f64,
    /// The model description's `min`.
    pub min: Option<f64>,
    /// The model description's `max`.
    pub max: Option<f64>,
}

impl Param {
    /// The half-width of a uniform or the σ of a normal, in the variable's unit.
    fn width(&self) -> f64 {
        if self.varied.absolute {
            self.varied.spread
        } else {
            self.varied.spread * self.base.abs()
        }
    }

    /// Refuses a distribution that can leave the declared range, naming the parameter.
    pub fn check(&self) -> Result<(), String> {
        let v = &self.varied;
        let range = || {
            format!(
                "[{}, {}]",
                self.min.map_or("-inf".into(), |m| m.to_string()),
                self.max.map_or("inf".into(), |m| m.to_string())
            )
        };
        let inside = |x: f64| self.min.is_none_or(|m| x >= m) && self.max.is_none_or(|m| x <= m);
        // A relative width is spread·|nominal|: nothing at all around 0.
        if matches!(v.dist, Dist::Uniform | Dist::Normal) && !v.absolute && self.base == 0.0 {
            return Err(format!(
                "'{}': a relative spread of a parameter whose nominal value is 0 varies nothing: \
                 give `absolute = true` (the spread in the variable's unit)",
                v.name
            ));
        }
        match v.dist {
            Dist::Uniform => {
                let (lo, hi) = (self.base - self.width(), self.base + self.width());
                if !(inside(lo) && inside(hi)) {
                    return Err(format!(
                        "'{}': uniform spread {} around {} spans [{lo}, {hi}], outside its range {}",
                        v.name,
                        v.spread,
                        self.base,
                        range()
                    ));
                }
            }
            Dist::Normal if self.min.is_some() || self.max.is_some() => {
                return Err(format!(
                    "'{}' has the range {}: a normal spread's tails leave it; use uniform (or \
                     lognormal for a positive parameter)",
                    v.name,
                    range()
                ));
            }
            Dist::Normal => {}
            Dist::Lognormal => {
                if self.base == 0.0 {
                    return Err(format!(
                        "'{}' is 0: a lognormal spread keeps it 0; use uniform or normal with \
                         `absolute = true`",
                        v.name
                    ));
                }
                // base · e^(σz) keeps the sign of base and is unbounded away from 0.
                let bounded_out = if self.base > 0.0 {
                    self.max.is_some() || self.min.is_some_and(|m| m > 0.0)
                } else {
                    self.min.is_some() || self.max.is_some_and(|m| m < 0.0)
                };
                if bounded_out {
                    return Err(format!(
                        "'{}' has the range {}: a lognormal spread of {} can leave it; use \
                         uniform",
                        v.name,
                        range(),
                        self.base
                    ));
                }
            }
            Dist::Grid => {
                if let Some(x) = v.values.iter().find(|&&x| !inside(x)) {
                    return Err(format!(
                        "'{}': grid value {x} is outside its range {}",
                        v.name,
                        range()
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The random stream of draw `index` under `seed`.
pub fn stream(seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

/// The values of draw `index` at `grid` (the grid parameters' values, in spec order), in
/// the order of `params`.
pub fn draw(params: &[Param], grid: &[f64], seed: u64, index: u64) -> Vec<f64> {
    let mut rng = stream(seed, index);
    let mut g = grid.iter();
    params
        .iter()
        .map(|p| match p.varied.dist {
            Dist::Grid => *g.next().expect("one grid value per grid parameter"),
            Dist::Uniform => {
                let w = p.width();
                Uniform::new_inclusive(p.base - w, p.base + w)
                    .expect("a finite, non-empty interval")
                    .sample(&mut rng)
            }
            Dist::Normal => Normal::new(p.base, p.width())
                .expect("a positive, finite σ")
                .sample(&mut rng),
            Dist::Lognormal => {
                let z: f64 = StandardNormal.sample(&mut rng);
                p.base * (p.varied.spread * z).exp()
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn param(dist: Dist, spread: f64, base: f64, min: Option<f64>) -> Param {
        Param {
            varied: Varied {
                name: "p.x".into(),
                dist,
                spread,
                absolute: false,
                values: vec![],
            },
            base,
            min,
            max: None,
        }
    }

    #[test]
    fn draws_are_reproducible_per_index_and_independent_of_the_others() {
        let ps = [
            param(Dist::Uniform, 0.3, 2.0, Some(0.0)),
            param(Dist::Normal, 0.1, 5.0, None),
            param(Dist::Lognormal, 0.2, 3.0, Some(0.0)),
        ];
        let a = draw(&ps, &[], 7, 41);
        assert_eq!(a, draw(&ps, &[], 7, 41));
        assert_ne!(a, draw(&ps, &[], 7, 42));
        assert_ne!(a, draw(&ps, &[], 8, 41));
        assert!((1.4..=2.6).contains(&a[0]), "{a:?}");
    }

    #[test]
    fn the_distributions_have_their_moments() {
        // 20 000 draws: sample mean and spread within a few standard errors of the exact ones.
        let ps = [
            param(Dist::Uniform, 0.3, 2.0, None),
            param(Dist::Normal, 0.1, 5.0, None),
            param(Dist::Lognormal, 0.2, 3.0, None),
        ];
        let n = 20_000;
        let draws: Vec<Vec<f64>> = (0..n).map(|i| draw(&ps, &[], 1, i)).collect();
        let stats = |k: usize| {
            let m = draws.iter().map(|d| d[k]).sum::<f64>() / n as f64;
            let v = draws.iter().map(|d| (d[k] - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            (m, v.sqrt())
        };
        let (m, s) = stats(0);
        // U(1.4, 2.6): mean 2, σ = 1.2/√12.
        assert!(
            (m - 2.0).abs() < 0.01 && (s - 1.2 / 12f64.sqrt()).abs() < 0.01,
            "{m} {s}"
        );
        let (m, s) = stats(1);
        assert!((m - 5.0).abs() < 0.01 && (s - 0.5).abs() < 0.01, "{m} {s}");
        // 3·e^(0.2 z): mean 3·e^(0.02), median 3.
        let (m, _) = stats(2);
        assert!((m - 3.0 * 0.02f64.exp()).abs() < 0.01, "{m}");
    }

    #[test]
    fn a_spread_that_leaves_the_range_is_refused_by_name() {
        assert!(param(Dist::Uniform, 0.3, 2.0, Some(0.0)).check().is_ok());
        let e = param(Dist::Uniform, 1.5, 2.0, Some(0.0))
            .check()
            .unwrap_err();
        assert!(
            e.contains("'p.x': uniform spread 1.5 around 2 spans [-1, 5]"),
            "{e}"
        );
        let e = param(Dist::Normal, 0.1, 2.0, Some(0.0))
            .check()
            .unwrap_err();
        assert!(
            e.contains("'p.x' has the range [0, inf]: a normal spread"),
            "{e}"
        );
        assert!(param(Dist::Lognormal, 0.3, 2.0, Some(0.0)).check().is_ok());
        let e = param(Dist::Lognormal, 0.3, 0.0, None).check().unwrap_err();
        assert!(e.contains("absolute = true"), "{e}");
        let mut g = param(Dist::Grid, 0.0, 2.0, Some(0.0));
        g.varied.values = vec![1.0, -1.0];
        assert!(g.check().unwrap_err().contains("grid value -1 is outside"));
    }

    #[test]
    fn a_relative_spread_around_0_is_refused_naming_the_fix() {
        // ± 30 % of 0 is [0, 0]: every draw would be the nominal value.
        for dist in [Dist::Uniform, Dist::Normal] {
            let p = param(dist, 0.3, 0.0, None);
            if dist == Dist::Uniform {
                assert_eq!(draw(std::slice::from_ref(&p), &[], 3, 5), [0.0]);
            }
            let e = p.check().unwrap_err();
            assert!(
                e.contains("'p.x': a relative spread of a parameter whose nominal value is 0 varies nothing: give `absolute = true`"),
                "{e}"
            );
            let mut abs = p.clone();
            abs.varied.absolute = true;
            assert!(abs.check().is_ok());
            let x = draw(&[abs], &[], 3, 5)[0];
            assert!(x != 0.0, "{dist:?}: {x}");
        }
    }
}
