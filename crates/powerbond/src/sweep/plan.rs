//! Planning a sweep: the varied parameters (`NAME=START:STOP:COUNT`, `NAME=V1,V2,...`,
//! `NAME~normal(MEAN,SD)`, `NAME~uniform(LOW,HIGH)`, `NAME~lognormal(MU,SIGMA)`, each
//! with an optional unit), the grid of runs (the cartesian product, the first parameter
//! varying slowest) times the Monte Carlo samples (ChaCha8 draws from a seed, the same
//! samples at every grid point), the shards of a sweep and parameter-name resolution.

use rand_chacha::rand_core::SeedableRng;
use rand_distr::Distribution;

/// How a `--vary` spec is written (for messages).
pub const SPEC_HELP: &str = "expected NAME=START:STOP:COUNT (e.g. K_p=20:80:7), NAME=V1,V2,... (e.g. M_L=100,500,1000), NAME~normal(MEAN,SD), NAME~uniform(LOW,HIGH) or NAME~lognormal(MU,SIGMA), optionally followed by a unit (\"P_S=180:210:4 bar\")";

/// A Monte Carlo distribution of a parameter, in the spec's unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dist {
    /// Normal with mean and standard deviation.
    Normal(f64, f64),
    /// Uniform on [low, high).
    Uniform(f64, f64),
    /// Log-normal: ln of the value normal with mean `mu` and deviation `sigma`.
    LogNormal(f64, f64),
}

/// The values of a varied parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Grid values in the spec's unit.
    Grid(Vec<f64>),
    /// Monte Carlo draws.
    Dist(Dist),
}

/// One `--vary`.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The model parameter (resolved full name).
    pub name: String,
    /// The unit written after the values, if any.
    pub unit: Option<String>,
    /// The values.
    pub values: Values,
    /// The spec as written after the name, for the table's header.
    pub spec: String,
}

/// Parse a `--vary` spec (the name is not checked here).
pub fn parse_vary(s: &str) -> Result<Vary, String> {
    let bad = |why: &str| format!("--vary '{s}': {why}; {SPEC_HELP}");
    let i = s
        .find(['=', '~'])
        .ok_or_else(|| bad("no '=' or '~' after the name"))?;
    let name = s[..i].trim();
    if name.is_empty() {
        return Err(bad("no parameter name"));
    }
    let mut rest = s[i + 1..].trim();
    let mut unit = None;
    if let Some((head, tail)) = rest.rsplit_once(char::is_whitespace) {
        if tail.starts_with(|c: char| c.is_alphabetic()) {
            crate::units::parse_unit(tail).map_err(|e| bad(&format!("unit '{tail}': {e}")))?;
            unit = Some(tail.to_string());
            rest = head.trim();
        }
    }
    let number = |t: &str, what: &str| -> Result<f64, String> {
        let t = t.trim();
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(bad(&format!("{what} '{t}' is not a finite number"))),
        }
    };
    let values = if s.as_bytes()[i] == b'=' {
        if rest.is_empty() {
            return Err(bad("no values"));
        }
        if rest.contains(':') {
            let parts: Vec<&str> = rest.split(':').collect();
            if parts.len() != 3 {
                return Err(bad("a range has three parts START:STOP:COUNT"));
            }
            let a = number(parts[0], "the start")?;
            let b = number(parts[1], "the stop")?;
            let n: usize = parts[2]
                .trim()
                .parse()
                .ok()
                .filter(|n| *n >= 1)
                .ok_or_else(|| {
                    bad(&format!(
                        "the count '{}' is not a whole number of at least 1",
                        parts[2].trim()
                    ))
                })?;
            if n == 1 && a != b {
                return Err(bad("a range of one value needs START = STOP"));
            }
            Values::Grid(linspace(a, b, n))
        } else {
            let v = rest
                .split(',')
                .map(|t| number(t, "the value"))
                .collect::<Result<Vec<_>, _>>()?;
            Values::Grid(v)
        }
    } else {
        let open = rest
            .find('(')
            .ok_or_else(|| bad("a distribution is written DIST(A,B)"))?;
        if !rest.ends_with(')') {
            return Err(bad("a distribution is written DIST(A,B)"));
        }
        let dist = rest[..open].trim();
        let args: Vec<&str> = rest[open + 1..rest.len() - 1].split(',').collect();
        if args.len() != 2 {
            return Err(bad(&format!("{dist}(..) takes two numbers")));
        }
        let a = number(args[0], "the first argument")?;
        let b = number(args[1], "the second argument")?;
        Values::Dist(match dist {
            "normal" if b > 0.0 => Dist::Normal(a, b),
            "normal" => return Err(bad("the standard deviation must be positive")),
            "uniform" if b > a => Dist::Uniform(a, b),
            "uniform" => return Err(bad("uniform(LOW,HIGH) needs LOW < HIGH")),
            "lognormal" if b > 0.0 => Dist::LogNormal(a, b),
            "lognormal" => return Err(bad("lognormal(MU,SIGMA) needs SIGMA > 0")),
            other => {
                return Err(bad(&format!(
                    "unknown distribution '{other}' (normal, uniform, lognormal)"
                )))
            }
        })
    };
    Ok(Vary {
        name: name.to_string(),
        unit,
        values,
        spec: s[i..].trim().to_string(),
    })
}

/// `n` evenly spaced values from `a` to `b`, both included (`b` exactly).
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n)
        .map(|k| {
            if k == n - 1 {
                b
            } else {
                a + (b - a) * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// Parse `I/N` into a 1-based shard and the shard count.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard '{s}': expected I/N with 1 <= I <= N, e.g. --shard 2/8");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let i: usize = i.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// Resolve a parameter name: exact, or the unique parameter whose last dotted part is it.
pub fn resolve(name: &str, names: &[String], what: &str) -> Result<String, String> {
    if names.iter().any(|n| n == name) {
        return Ok(name.to_string());
    }
    let suffix = format!(".{name}");
    let hits: Vec<&String> = names.iter().filter(|n| n.ends_with(&suffix)).collect();
    match hits.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(format!(
            "{what} '{name}': the model has no parameter '{name}' (parameters: {})",
            names.join(", ")
        )),
        many => Err(format!(
            "{what} '{name}': ambiguous, it may be {}",
            many.iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// Most runs of a sweep (grid points times samples): checked before the draws are made.
pub const MAX_RUNS: usize = 100_000_000;

/// The runs of a sweep.
pub struct Plan {
    /// The varied parameters, in the order given.
    pub vary: Vec<Vary>,
    /// Grid points (outer) times samples (inner).
    grid_sizes: Vec<usize>,
    /// The Monte Carlo draws, flat: `draws[sample * n_mc + k]` for the k-th `~` parameter.
    draws: Vec<f64>,
    /// The number of `~` parameters (the stride of `draws`).
    n_mc: usize,
    /// Monte Carlo samples per grid point (1 without `~` parameters).
    pub samples: usize,
    /// Runs in all.
    pub total: usize,
}

impl Plan {
    /// The runs of `vary` with `samples` Monte Carlo draws (required with, and only with,
    /// a `~` parameter) from the ChaCha8 generator seeded with `seed`; at most 100 million.
    pub fn new(vary: Vec<Vary>, samples: Option<usize>, seed: u64) -> Result<Plan, String> {
        let n_mc = vary
            .iter()
            .filter(|v| matches!(v.values, Values::Dist(_)))
            .count();
        let samples = match (samples, n_mc) {
            (Some(0), _) => return Err("--samples must be at least 1".into()),
            (Some(_), 0) => {
                return Err(
                    "--samples needs a Monte Carlo parameter, e.g. --vary 'M_L~normal(500,50)'"
                        .into(),
                )
            }
            (None, k) if k > 0 => {
                return Err("a --vary NAME~DIST(..) needs --samples N".into());
            }
            (s, _) => s.unwrap_or(1),
        };
        // The size is checked before anything is drawn or allocated.
        let grid_sizes: Vec<usize> = vary
            .iter()
            .filter_map(|v| match &v.values {
                Values::Grid(g) => Some(g.len()),
                Values::Dist(_) => None,
            })
            .collect();
        let total = grid_sizes
            .iter()
            .try_fold(samples, |acc, n| acc.checked_mul(*n))
            .filter(|t| *t <= MAX_RUNS)
            .ok_or_else(|| {
                let grid = if grid_sizes.is_empty() {
                    String::new()
                } else {
                    format!(
                        " times a grid of {}",
                        grid_sizes
                            .iter()
                            .map(|n| n.to_string())
                            .collect::<Vec<_>>()
                            .join(" x ")
                    )
                };
                format!(
                    "the sweep has more than {} million runs ({samples} samples{grid}); the limit is checked before any draw",
                    MAX_RUNS / 1_000_000,
                )
            })?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let dists: Vec<Dist> = vary
            .iter()
            .filter_map(|v| match v.values {
                Values::Dist(d) => Some(d),
                Values::Grid(_) => None,
            })
            .collect();
        let mut draws = Vec::with_capacity(if n_mc > 0 { samples * n_mc } else { 0 });
        if n_mc > 0 {
            for _ in 0..samples {
                for d in &dists {
                    let x = match *d {
                        Dist::Normal(m, s) => rand_distr::Normal::new(m, s)
                            .map_err(|e| e.to_string())?
                            .sample(&mut rng),
                        Dist::Uniform(a, b) => rand_distr::Uniform::new(a, b)
                            .map_err(|e| e.to_string())?
                            .sample(&mut rng),
                        Dist::LogNormal(m, s) => rand_distr::LogNormal::new(m, s)
                            .map_err(|e| e.to_string())?
                            .sample(&mut rng),
                    };
                    draws.push(x);
                }
            }
        }
        Ok(Plan {
            vary,
            grid_sizes,
            draws,
            n_mc,
            samples,
            total,
        })
    }

    /// The value of each varied parameter in run `r`, in the spec's unit.
    pub fn values(&self, r: usize) -> Vec<f64> {
        let sample = r % self.samples;
        let mut g = r / self.samples;
        // Mixed radix, the last grid parameter fastest.
        let mut idx = vec![0; self.grid_sizes.len()];
        for k in (0..self.grid_sizes.len()).rev() {
            idx[k] = g % self.grid_sizes[k];
            g /= self.grid_sizes[k];
        }
        let (mut gk, mut mk) = (0, 0);
        self.vary
            .iter()
            .map(|v| match &v.values {
                Values::Grid(vals) => {
                    gk += 1;
                    vals[idx[gk - 1]]
                }
                Values::Dist(_) => {
                    mk += 1;
                    self.draws[sample * self.n_mc + mk - 1]
                }
            })
            .collect()
    }
}

/// The value text handed to the model (`ModelSpec::set`).
pub fn value_text(v: f64, unit: &Option<String>) -> String {
    match unit {
        Some(u) => format!("{v} {u}"),
        None => format!("{v}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_specs() {
        let v = parse_vary("K_p=20:80:7").unwrap();
        assert_eq!(v.name, "K_p");
        assert_eq!(
            v.values,
            Values::Grid(vec![20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0])
        );
        let v = parse_vary("P_S = 180, 210 bar").unwrap();
        assert_eq!(v.unit.as_deref(), Some("bar"));
        assert_eq!(v.values, Values::Grid(vec![180.0, 210.0]));
        let v = parse_vary("M_L~normal(500, 50) kg").unwrap();
        assert_eq!(v.values, Values::Dist(Dist::Normal(500.0, 50.0)));
        for bad in [
            "K_p",
            "=1,2",
            "K_p=20:80",
            "K_p=20:80:0",
            "K_p=a,b",
            "K_p~gauss(1,2)",
            "K_p~normal(1,-2)",
            "K_p~uniform(2,1)",
            "K_p=1:2:3 furlongs_per_fortnight",
        ] {
            assert!(parse_vary(bad).is_err(), "{bad} should be rejected");
        }
    }

    #[test]
    fn plan_order_and_draws() {
        let vary = vec![
            parse_vary("a=1,2").unwrap(),
            parse_vary("b=10,20,30").unwrap(),
        ];
        let p = Plan::new(vary, None, 0).unwrap();
        assert_eq!(p.total, 6);
        assert_eq!(p.values(0), vec![1.0, 10.0]);
        assert_eq!(p.values(2), vec![1.0, 30.0]);
        assert_eq!(p.values(3), vec![2.0, 10.0]);
        let vary = vec![
            parse_vary("a=1,2").unwrap(),
            parse_vary("m~uniform(5,6)").unwrap(),
        ];
        let p = Plan::new(vary.clone(), Some(3), 7).unwrap();
        assert_eq!(p.total, 6);
        // The same samples at each grid point.
        assert_eq!(p.values(1)[1], p.values(4)[1]);
        assert!((5.0..6.0).contains(&p.values(2)[1]));
        let q = Plan::new(vary, Some(3), 8).unwrap();
        assert_ne!(p.values(0)[1], q.values(0)[1]);
    }
}
