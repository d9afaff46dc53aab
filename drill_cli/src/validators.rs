//! The value parsers of the flags, one set for every subcommand: numbers that must be finite,
//! positive or not negative, and grids of them (`START:STOP:COUNT` or a comma list). Each
//! error says what is wrong with the value; clap adds the flag's name.

fn number(s: &str) -> Result<f64, String> {
    s.parse().map_err(|_| format!("'{s}' is not a number"))
}

/// A finite number.
pub fn finite(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{s}' is not a finite number"))
    }
}

/// A finite number greater than zero.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("'{s}' must be a finite number greater than zero"))
    }
}

/// A finite number, zero or more.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("'{s}' must be a finite number, not negative"))
    }
}

/// A parsed list of grid values, increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid(pub Vec<f64>);

/// The comma list the grid parses back from (a flag's default in `--help`).
impl std::fmt::Display for Grid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let items: Vec<String> = self.0.iter().map(f64::to_string).collect();
        f.write_str(&items.join(","))
    }
}

/// Grid values: each finite and above `min_exclusive`, or not negative if that is `None`.
fn parse_grid(s: &str, min_exclusive: Option<f64>) -> Result<Grid, String> {
    let num = |x: &str| -> Result<f64, String> {
        let v = finite(x.trim())?;
        match min_exclusive {
            Some(m) if v <= m => Err(format!("{v} must be greater than {m}")),
            None if v < 0.0 => Err(format!("{v} must not be negative")),
            _ => Ok(v),
        }
    };
    let values = if s.contains(':') {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err("expected START:STOP:COUNT or a comma list".into());
        }
        let (a, b) = (num(parts[0])?, num(parts[1])?);
        let n: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| format!("count '{}' is not a whole number", parts[2].trim()))?;
        if n == 0 {
            return Err("count must be at least 1".into());
        }
        if n == 1 {
            if a != b {
                return Err(format!("a count of 1 needs START = STOP (got {a} and {b})"));
            }
            vec![a]
        } else {
            if b <= a {
                return Err(format!("STOP {b} must be greater than START {a}"));
            }
            (0..n)
                .map(|i| {
                    if i == n - 1 {
                        b
                    } else {
                        a + (b - a) * i as f64 / (n - 1) as f64
                    }
                })
                .collect()
        }
    } else {
        s.split(',').map(num).collect::<Result<Vec<_>, _>>()?
    };
    if values.windows(2).any(|w| w[1] <= w[0]) {
        return Err("values must increase".into());
    }
    if values.len() > 10_000 {
        return Err("more than 10000 values".into());
    }
    Ok(Grid(values))
}

/// A grid of values greater than zero (setpoints, speeds).
pub fn positive_grid(s: &str) -> Result<Grid, String> {
    parse_grid(s, Some(0.0))
}

/// A grid of values zero or more (μ, WOB, brake forces).
pub fn non_negative_grid(s: &str) -> Result<Grid, String> {
    parse_grid(s, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_must_be_finite_and_in_range() {
        assert_eq!(finite("-2.5"), Ok(-2.5));
        assert!(finite("abc").unwrap_err().contains("not a number"));
        assert!(finite("inf").unwrap_err().contains("not a finite number"));
        assert!(finite("nan").unwrap_err().contains("not a finite number"));
        assert_eq!(positive("0.1"), Ok(0.1));
        assert!(positive("0").unwrap_err().contains("greater than zero"));
        assert!(positive("inf").unwrap_err().contains("finite"));
        assert!(positive("x").unwrap_err().contains("not a number"));
        assert_eq!(non_negative("0"), Ok(0.0));
        assert!(non_negative("-1").unwrap_err().contains("not negative"));
        assert!(non_negative("nan").unwrap_err().contains("finite"));
    }

    #[test]
    fn grids_parse_and_refuse_bad_ranges() {
        assert_eq!(positive_grid("3:15:13").unwrap().0.len(), 13);
        assert_eq!(positive_grid("3:15:13").unwrap().0[12], 15.0);
        assert_eq!(positive_grid("2,4.5").unwrap().0, vec![2.0, 4.5]);
        assert_eq!(positive_grid("6:6:1").unwrap().0, vec![6.0]);
        assert!(positive_grid("5:3:2").unwrap_err().contains("greater"));
        assert!(positive_grid("0,1").is_err());
        assert!(non_negative_grid("0.2,-0.1")
            .unwrap_err()
            .contains("negative"));
        assert!(non_negative_grid("0.4,0.2")
            .unwrap_err()
            .contains("increase"));
        assert!(non_negative_grid("0:1").is_err());
        assert!(non_negative_grid("1, nan").unwrap_err().contains("finite"));
    }

    #[test]
    fn a_grid_prints_as_the_list_it_parses_from() {
        let g = Grid(vec![2.5, 47.0, 100.0]);
        assert_eq!(g.to_string(), "2.5,47,100");
        assert_eq!(positive_grid(&g.to_string()), Ok(g));
    }
}
