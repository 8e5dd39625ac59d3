//! Phase functions (DESIGN.md §2): isotropic, Henyey–Greenstein, the Schlick lobe and the
//! paper's two-lobe Schlick mixture, with their inverse-CDF samplers.
//!
//! mu = dot(w_in, w_out) is the cosine between propagation directions (mu = 1: straight on).
//! Every value is a density per steradian over w_out, normalised: 2 pi int_{-1}^{1} p dmu = 1.
//!
//! Near-delta lobes: a lobe parameter with |k| or |g| >= [`DELTA_LIMIT`] is a delta lobe.
//! Sampling it returns mu = sign(k) exactly (light passes straight on, or straight back), and
//! its value is that of the lobe at |k| = DELTA_LIMIT, finite everywhere: no NaN, no infinity.

use std::f64::consts::PI;

/// |k| or |g| from which a lobe is sampled as a delta (and evaluated at this parameter).
pub const DELTA_LIMIT: f64 = 1.0 - 1e-6;

/// One lobe of a phase function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lobe {
    Isotropic,
    /// p_g(mu) = (1 - g^2) / (4 pi (1 + g^2 - 2 g mu)^(3/2)), mean cosine g.
    HenyeyGreenstein(f64),
    /// p_k(mu) = (1 - k^2) / (4 pi (1 - k mu)^2), k > 0 forward.
    Schlick(f64),
}

impl Lobe {
    fn parameter(self) -> f64 {
        match self {
            Lobe::Isotropic => 0.0,
            Lobe::HenyeyGreenstein(g) => g.clamp(-DELTA_LIMIT, DELTA_LIMIT),
            Lobe::Schlick(k) => k.clamp(-DELTA_LIMIT, DELTA_LIMIT),
        }
    }

    fn is_delta(self) -> bool {
        match self {
            Lobe::Isotropic => false,
            Lobe::HenyeyGreenstein(x) | Lobe::Schlick(x) => x.abs() >= DELTA_LIMIT,
        }
    }

    /// The density per steradian at cosine mu.
    pub fn value(self, mu: f64) -> f64 {
        let x = self.parameter();
        match self {
            Lobe::Isotropic => 1.0 / (4.0 * PI),
            Lobe::HenyeyGreenstein(_) => {
                let denominator = (1.0 + x * x - 2.0 * x * mu).max(f64::MIN_POSITIVE);
                (1.0 - x * x) / (4.0 * PI * denominator * denominator.sqrt())
            }
            Lobe::Schlick(_) => {
                let d = 1.0 - x * mu;
                (1.0 - x * x) / (4.0 * PI * d * d)
            }
        }
    }

    /// The cosine mu for a uniform u in [0, 1) by inverting the lobe's CDF in mu.
    pub fn sample_mu(self, u: f64) -> f64 {
        let x = self.parameter();
        if self.is_delta() {
            return x.signum();
        }
        let mu = match self {
            Lobe::Isotropic => 2.0 * u - 1.0,
            // Schlick: mu = (2u - 1 + k) / (1 - k + 2 k u), exact at k = 0.
            Lobe::Schlick(_) => (2.0 * u - 1.0 + x) / (1.0 - x + 2.0 * x * u),
            Lobe::HenyeyGreenstein(_) if x.abs() < 1e-5 => 2.0 * u - 1.0,
            Lobe::HenyeyGreenstein(_) => {
                let s = (1.0 - x * x) / (1.0 - x + 2.0 * x * u);
                (1.0 + x * x - s * s) / (2.0 * x)
            }
        };
        mu.clamp(-1.0, 1.0)
    }

    /// The mean cosine: g for HG; 1/k + (1 - k^2)/(2 k^2) ln((1 - k)/(1 + k)) for Schlick
    /// (series 2k/3 + 2k^3/15 for small k).
    pub fn mean_cosine(self) -> f64 {
        let x = self.parameter();
        match self {
            Lobe::Isotropic => 0.0,
            Lobe::HenyeyGreenstein(_) => x,
            Lobe::Schlick(_) if x.abs() < 1e-3 => 2.0 * x / 3.0 + 2.0 * x.powi(3) / 15.0,
            Lobe::Schlick(_) => {
                1.0 / x + (1.0 - x * x) / (2.0 * x * x) * ((1.0 - x) / (1.0 + x)).ln()
            }
        }
    }
}

/// A phase function: one lobe, or the mixture r p_k + (1 - r) p_k' sampled by choosing the
/// first lobe with probability r.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    first: Lobe,
    second: Lobe,
    /// Weight of the first lobe, in [0, 1].
    r: f64,
}

impl Phase {
    pub fn lobe(lobe: Lobe) -> Phase {
        Phase {
            first: lobe,
            second: lobe,
            r: 1.0,
        }
    }

    /// The paper's two-lobe Schlick mixture; errors unless r in [0, 1] and |k|, |k'| <= 1.
    pub fn schlick_mixture(r: f64, k: f64, k2: f64) -> crate::Result<Phase> {
        if !((0.0..=1.0).contains(&r) && k.abs() <= 1.0 && k2.abs() <= 1.0) {
            return Err(crate::Error::Usage(format!(
                "schlick2:{r},{k},{k2}: need r in [0, 1] and |k|, |k'| <= 1"
            )));
        }
        Ok(Phase {
            first: Lobe::Schlick(k),
            second: Lobe::Schlick(k2),
            r,
        })
    }

    /// `haze`: strongly forward scattering by droplets about the size of the wavelength
    /// (Mie's hazy regime): 90 % in a Schlick lobe k = 0.8 (the forward peak), 10 % in a
    /// backward lobe k = -0.4 (the glory side); mean cosine 0.541, near the g = 0.6 of
    /// BENCHMARK.md, with more back-scatter than a single HG lobe.
    pub fn haze() -> Phase {
        Phase::schlick_mixture(0.9, 0.8, -0.4).expect("valid preset")
    }

    /// `rayleigh`-like: equal forward and backward scattering, 1/2 p_0.5 + 1/2 p_-0.5
    /// (symmetric in mu, mean cosine 0, peaked along the axis like Rayleigh's 1 + mu^2).
    pub fn rayleigh_like() -> Phase {
        Phase::schlick_mixture(0.5, 0.5, -0.5).expect("valid preset")
    }

    /// The density per steradian at cosine mu.
    pub fn value(&self, mu: f64) -> f64 {
        self.r * self.first.value(mu) + (1.0 - self.r) * self.second.value(mu)
    }

    /// A cosine sampled from the mixture: `u_lobe` chooses the lobe, `u` inverts its CDF.
    pub fn sample_mu(&self, u_lobe: f64, u: f64) -> f64 {
        if u_lobe < self.r {
            self.first.sample_mu(u)
        } else {
            self.second.sample_mu(u)
        }
    }

    pub fn mean_cosine(&self) -> f64 {
        self.r * self.first.mean_cosine() + (1.0 - self.r) * self.second.mean_cosine()
    }

    /// True when the phase function is isotropic (one direction bin is enough).
    pub fn is_isotropic(&self) -> bool {
        self.first == Lobe::Isotropic && (self.r == 1.0 || self.second == Lobe::Isotropic)
    }
}

impl std::str::FromStr for Phase {
    type Err = crate::Error;

    /// `isotropic`, `haze`, `rayleigh`, `hg:G`, `schlick:K` or `schlick2:R,K,K2`.
    fn from_str(text: &str) -> crate::Result<Phase> {
        let bad = || {
            crate::Error::Usage(format!(
                "phase '{text}': use isotropic, haze, rayleigh, hg:G, schlick:K or schlick2:R,K,K2 (|g|, |k| <= 1)"
            ))
        };
        let numbers = |list: &str| -> crate::Result<Vec<f64>> {
            list.split(',')
                .map(|x| x.trim().parse::<f64>().map_err(|_| bad()))
                .collect()
        };
        let parameter = |list: &str| -> crate::Result<f64> {
            match numbers(list)?.as_slice() {
                [x] if x.abs() <= 1.0 => Ok(*x),
                _ => Err(bad()),
            }
        };
        match text.split_once(':') {
            None => match text {
                "isotropic" => Ok(Phase::lobe(Lobe::Isotropic)),
                "haze" => Ok(Phase::haze()),
                "rayleigh" => Ok(Phase::rayleigh_like()),
                _ => Err(bad()),
            },
            Some(("hg", g)) => Ok(Phase::lobe(Lobe::HenyeyGreenstein(parameter(g)?))),
            Some(("schlick", k)) => Ok(Phase::lobe(Lobe::Schlick(parameter(k)?))),
            Some(("schlick2", list)) => match numbers(list)?.as_slice() {
                [r, k, k2] => Phase::schlick_mixture(*r, *k, *k2),
                _ => Err(bad()),
            },
            _ => Err(bad()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_specs_parse_and_bad_ones_are_refused() {
        assert_eq!(
            "hg:0.6".parse::<Phase>().unwrap(),
            Phase::lobe(Lobe::HenyeyGreenstein(0.6))
        );
        assert_eq!(
            "schlick2:0.9,0.8,-0.4".parse::<Phase>().unwrap(),
            Phase::haze()
        );
        assert_eq!(
            "isotropic".parse::<Phase>().unwrap(),
            Phase::lobe(Lobe::Isotropic)
        );
        for bad in ["hg:1.5", "hg:", "mie", "schlick2:0.5,0.2", "schlick:x"] {
            assert!(bad.parse::<Phase>().is_err(), "{bad}");
        }
    }

    fn all() -> Vec<Phase> {
        let mut phases = vec![
            Phase::lobe(Lobe::Isotropic),
            Phase::haze(),
            Phase::rayleigh_like(),
        ];
        for x in [-0.95, -0.5, -1e-7, 0.0, 0.3, 0.9, 0.95] {
            phases.push(Phase::lobe(Lobe::HenyeyGreenstein(x)));
            phases.push(Phase::lobe(Lobe::Schlick(x)));
        }
        phases.push(Phase::schlick_mixture(0.3, 0.7, -0.2).unwrap());
        phases
    }

    /// 2 pi int f(mu) dmu by composite Simpson on n intervals.
    fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let sum: f64 = (0..=n)
            .map(|i| {
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * f(a + i as f64 * h)
            })
            .sum();
        2.0 * PI * sum * h / 3.0
    }

    #[test]
    fn every_phase_function_is_normalised_and_has_its_mean_cosine() {
        for phase in all() {
            // Graded intervals near mu = +-1 resolve the peaks of lobes up to |k| = 0.95.
            let edges = [-1.0, -0.999, -0.99, -0.9, 0.0, 0.9, 0.99, 0.999, 1.0];
            let norm: f64 = edges
                .windows(2)
                .map(|w| integrate(|mu| phase.value(mu), w[0], w[1], 4000))
                .sum();
            let mean: f64 = edges
                .windows(2)
                .map(|w| integrate(|mu| mu * phase.value(mu), w[0], w[1], 4000))
                .sum();
            assert!((norm - 1.0).abs() < 1e-6, "{phase:?}: integral {norm}");
            assert!(
                (mean - phase.mean_cosine()).abs() < 1e-6,
                "{phase:?}: mean {mean} vs {}",
                phase.mean_cosine()
            );
        }
    }

    #[test]
    fn the_sampler_inverts_the_cdf() {
        // CDF(mu(u)) = u: integrate the density up to the sampled mu.
        for phase in all().into_iter().filter(|p| p.r == 1.0) {
            for u in [0.01, 0.2, 0.5, 0.77, 0.99] {
                let mu = phase.sample_mu(0.0, u);
                let cdf = integrate(|m| phase.value(m), -1.0, mu, 20000);
                assert!(
                    (cdf - u).abs() < 1e-4,
                    "{phase:?}: u {u} -> mu {mu}, cdf {cdf}"
                );
            }
        }
    }

    #[test]
    fn the_presets_are_forward_and_symmetric() {
        assert!(
            (Phase::haze().mean_cosine() - 0.541).abs() < 1e-3,
            "{}",
            Phase::haze().mean_cosine()
        );
        let r = Phase::rayleigh_like();
        assert!(r.mean_cosine().abs() < 1e-15);
        assert!((r.value(0.7) - r.value(-0.7)).abs() < 1e-15);
        assert!(Phase::lobe(Lobe::Isotropic).is_isotropic() && !r.is_isotropic());
    }

    #[test]
    fn delta_lobes_pass_light_straight_on_without_nan() {
        for x in [1.0, -1.0, DELTA_LIMIT, 0.9999999] {
            for lobe in [Lobe::HenyeyGreenstein(x), Lobe::Schlick(x)] {
                for u in [0.0, 1e-12, 0.5, 1.0 - 1e-16] {
                    assert_eq!(lobe.sample_mu(u), x.signum(), "{lobe:?}");
                }
                for mu in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                    let v = lobe.value(mu);
                    assert!(v.is_finite() && v >= 0.0, "{lobe:?} at {mu}: {v}");
                }
            }
        }
        // Just below the limit the sampler is still continuous and inside [-1, 1].
        let lobe = Lobe::HenyeyGreenstein(0.9999);
        assert!(
            (0..1000)
                .map(|i| lobe.sample_mu(i as f64 / 1000.0))
                .all(|mu| (-1.0..=1.0).contains(&mu))
        );
        assert!(Phase::schlick_mixture(1.2, 0.0, 0.0).is_err());
    }
}
