//! The chain as a node meets it: samples of the discs' angles arrive at whatever rate the plant
//! publishes, and the chain polls them every Ts of their stamps, as LabVIEW polled the encoders
//! on its own clock. Between polls the controller holds its last answer, as the rig's drive held
//! the last PWM value.

use super::{Chain, ChainConfig, Measured};

/// A [`Chain`] polled on the stamps of the samples offered to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampler {
    chain: Chain,
    next_poll: Option<f64>,
}

impl Sampler {
    pub fn new(cfg: ChainConfig) -> Self {
        Self {
            chain: Chain::new(cfg),
            next_poll: None,
        }
    }

    pub fn config(&self) -> &ChainConfig {
        self.chain.config()
    }

    /// The chain's reading when the sample stamped `t` [s] is due for a poll, `None` between
    /// polls. The first sample polls; a poll is due once `t` reaches the previous poll plus Ts
    /// (within a millionth of Ts, for stamps that are rounded to nanoseconds). After a gap of
    /// more than one period the polls restart from the sample that ends it.
    pub fn offer(&mut self, t: f64, theta_top: f64, theta_bit: f64) -> Option<Measured> {
        let ts = self.chain.config().period();
        let due = match self.next_poll {
            None => true,
            Some(next) => t >= next - 1e-6 * ts,
        };
        if !due {
            return None;
        }
        self.next_poll = Some(match self.next_poll {
            Some(next) if t < next + ts => next + ts,
            _ => t + ts,
        });
        Some(self.chain.poll(theta_top, theta_bit))
    }

    /// Forgets the chain's memory and the poll clock (a plant restart, a clock reset).
    pub fn reset(&mut self) {
        self.chain.reset();
        self.next_poll = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> ChainConfig {
        ChainConfig {
            sample_rate: 30.0,
            counts_per_rev: 2048,
            fir_order: 5,
            fir_cutoff_ratio: 0.1,
            twist_average: 5,
        }
    }

    #[test]
    fn samples_at_300_hz_are_polled_every_tenth_and_read_as_the_chain_polled_directly() {
        let omega = 10.0;
        let mut s = Sampler::new(cfg());
        let mut direct = Chain::new(cfg());
        let mut polls = Vec::new();
        for n in 0..3000 {
            let t = n as f64 / 300.0;
            if let Some(m) = s.offer(t, omega * t, omega * t - 0.01) {
                polls.push(n);
                assert_eq!(m, direct.poll(omega * t, omega * t - 0.01), "poll at {t} s");
            }
        }
        assert_eq!(polls.len(), 300);
        assert!(polls.windows(2).all(|w| w[1] - w[0] == 10), "{polls:?}");
    }

    #[test]
    fn every_sample_polls_when_they_come_at_the_chain_rate_and_a_gap_restarts_the_clock() {
        let mut s = Sampler::new(cfg());
        // Stamps at 30 Hz, rounded to nanoseconds as a ROS stamp is.
        let stamp = |n: u64| (n * 1_000_000_000 / 30) as f64 * 1e-9;
        assert!((0..90).all(|n| s.offer(stamp(n), 0.0, 0.0).is_some()));
        // 1 s of silence: the next sample polls at once, and the one 1/60 s after it does not.
        assert!(s.offer(stamp(89) + 1.0, 0.0, 0.0).is_some());
        assert!(s.offer(stamp(89) + 1.0 + 1.0 / 60.0, 0.0, 0.0).is_none());
        assert!(s.offer(stamp(89) + 1.0 + 1.0 / 30.0, 0.0, 0.0).is_some());
    }
}
