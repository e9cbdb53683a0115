//! A transfer function's order as `coaxsim fit tf --orders` gives it, and MATLAB's fit
//! percentage by which the orders are compared.

use serde::Serialize;

use super::FitError;

/// A model order: n poles and m ≤ n zeros.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Order {
    /// Number of poles n, 1 to 10.
    pub poles: usize,
    /// Number of zeros m, 0 to n.
    pub zeros: usize,
}

impl Order {
    /// Parses `"5:4"` (poles:zeros).
    pub fn parse(s: &str) -> Result<Order, FitError> {
        let bad = || {
            FitError::Argument(format!(
                "order '{s}': expected POLES:ZEROS with 1 ≤ POLES ≤ 10 and 0 ≤ ZEROS ≤ POLES, e.g. 5:4"
            ))
        };
        let (p, z) = s.trim().split_once(':').ok_or_else(bad)?;
        let poles: usize = p.trim().parse().map_err(|_| bad())?;
        let zeros: usize = z.trim().parse().map_err(|_| bad())?;
        if !(1..=10).contains(&poles) || zeros > poles {
            return Err(bad());
        }
        Ok(Order { poles, zeros })
    }

    /// Parses a comma-separated list, `"1:0,1:1,2:2"`.
    pub fn parse_list(s: &str) -> Result<Vec<Order>, FitError> {
        s.split(',').map(Order::parse).collect()
    }

    /// Number of free coefficients, n + m + 1.
    pub fn parameters(&self) -> usize {
        self.poles + self.zeros + 1
    }
}

impl std::fmt::Display for Order {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} pole{} {} zero{}",
            self.poles,
            plural(self.poles),
            self.zeros,
            plural(self.zeros)
        )
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// MATLAB's fit percentage, `100·(1 − ‖y − ŷ‖/‖y − ȳ‖)`: 100 is a perfect fit, 0 is no better
/// than the mean, and it is negative for worse. NaN when ŷ diverged.
pub fn fit_percent(y: &[f64], yhat: &[f64]) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
    let err: f64 = y.iter().zip(yhat).map(|(a, b)| (a - b) * (a - b)).sum();
    let spread: f64 = y.iter().map(|a| (a - mean) * (a - mean)).sum();
    100.0 * (1.0 - (err / spread).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_parse_and_refuse() {
        let o = Order::parse_list("1:0, 5:4,7:7").unwrap();
        assert_eq!(o[1], Order { poles: 5, zeros: 4 });
        for bad in ["5", "2:3", "0:0", "11:1", "a:b"] {
            assert!(Order::parse(bad).is_err(), "{bad}");
        }
    }
}
