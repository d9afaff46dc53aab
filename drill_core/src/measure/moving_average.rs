//! A moving average over the last n samples (the thesis's torsion plots: 5 points, L1395).

use std::collections::VecDeque;

#[derive(Debug, Clone, PartialEq)]
pub struct MovingAverage {
    n: usize,
    window: VecDeque<f64>,
    sum: f64,
}

impl MovingAverage {
    pub fn new(n: usize) -> Self {
        Self {
            n: n.max(1),
            window: VecDeque::with_capacity(n.max(1)),
            sum: 0.0,
        }
    }

    /// The mean of the last n samples (of all so far while fewer have come).
    pub fn step(&mut self, x: f64) -> f64 {
        if self.window.len() == self.n {
            self.sum -= self.window.pop_front().unwrap_or(0.0);
        }
        self.window.push_back(x);
        self.sum += x;
        self.sum / self.window.len() as f64
    }

    pub fn reset(&mut self) {
        self.window.clear();
        self.sum = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn averages_the_last_n() {
        let mut m = MovingAverage::new(5);
        let out: Vec<f64> = (1..=7).map(|k| m.step(f64::from(k))).collect();
        assert_eq!(out, vec![1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0]);
    }
}
