//! WOB regulation (thesis Fig. 3.9, 3.16): keep the motor within its torque limit by backing
//! off the weight on bit. Its aim is the motor's limit, not damping; it composes with any speed
//! controller.

use super::filters::Butterworth2;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WobRegulatorConfig {
    /// Butterworth cut-off on |motor torque| [Hz].
    pub cutoff: f64,
    /// Reduce WOB when filtered torque ≥ threshold · max torque.
    pub threshold: f64,
    /// Restore WOB when filtered torque < release · max torque.
    pub release: f64,
    /// [N/s]
    pub reduce_rate: f64,
    /// [N/s]
    pub restore_rate: f64,
    /// Lowest WOB as a fraction of the command.
    pub min_fraction: f64,
    /// [N m]
    pub max_torque: f64,
}

#[derive(Debug, Clone)]
pub struct WobRegulator {
    pub config: WobRegulatorConfig,
    filter: Butterworth2,
    /// How far below the command the WOB is held [N]. Tracking the deficit rather than the
    /// WOB itself lets an operator's new command act at once, while a reduction is only ever
    /// undone at the restore rate.
    deficit: f64,
}

impl WobRegulator {
    pub fn new(config: WobRegulatorConfig) -> Self {
        Self {
            config,
            filter: Butterworth2::new(config.cutoff),
            deficit: 0.0,
        }
    }

    /// New settings for a running regulator: its filter keeps its state unless the cut-off
    /// changed, and a reduction in force stays in force.
    pub fn reconfigure(&mut self, config: WobRegulatorConfig) {
        let deficit = self.deficit;
        if config.cutoff != self.config.cutoff {
            *self = Self::new(config);
            self.deficit = deficit;
        } else {
            self.config = config;
        }
    }

    pub fn reset(&mut self) {
        self.filter.reset();
        self.deficit = 0.0;
    }

    /// The filtered |motor torque| [N m] the regulator acts on.
    pub fn filtered_torque(&self) -> f64 {
        self.filter.value()
    }

    /// The WOB [N] to apply, given the operator's command and the measured motor torque.
    pub fn update(&mut self, wob_command: f64, motor_torque: f64, dt: f64) -> f64 {
        let c = self.config;
        let filtered = self.filter.update(motor_torque.abs(), dt);
        if filtered >= c.threshold * c.max_torque {
            self.deficit += c.reduce_rate * dt;
        } else if filtered < c.release * c.max_torque {
            self.deficit -= c.restore_rate * dt;
        }
        let max_deficit = (1.0 - c.min_fraction) * wob_command.max(0.0);
        self.deficit = self.deficit.clamp(0.0, max_deficit);
        let wob = wob_command - self.deficit;
        wob
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reg() -> WobRegulator {
        WobRegulator::new(WobRegulatorConfig {
            cutoff: 1.0,
            threshold: 0.9,
            release: 0.8,
            reduce_rate: 1000.0,
            restore_rate: 100.0,
            min_fraction: 0.2,
            max_torque: 100.0,
        })
    }

    #[test]
    fn backs_off_over_the_threshold_and_restores_at_a_bounded_rate() {
        let mut r = reg();
        let dt = 0.01;
        let mut wob = 0.0;
        for _ in 0..1000 {
            wob = r.update(10_000.0, 95.0, dt);
        }
        assert!((wob - 2000.0).abs() < 1e-9, "floor at 20 %: {wob}");
        let mut prev = wob;
        for _ in 0..1000 {
            wob = r.update(10_000.0, 50.0, dt);
            assert!(
                wob - prev <= 100.0 * dt + 1e-9,
                "restore faster than its rate"
            );
            prev = wob;
        }
        assert!(wob > 2000.0 && wob <= 10_000.0);
        // Inside the hysteresis band (between release and threshold) the WOB holds.
        for _ in 0..300 {
            r.update(10_000.0, 85.0, dt);
        }
        let held = r.update(10_000.0, 85.0, dt);
        for _ in 0..300 {
            r.update(10_000.0, 85.0, dt);
        }
        assert!((r.update(10_000.0, 85.0, dt) - held).abs() < 1e-9);
    }

    #[test]
    fn passes_the_command_through_below_the_limit() {
        let mut r = reg();
        for _ in 0..100 {
            assert_eq!(r.update(5000.0, 10.0, 0.01), 5000.0);
        }
        assert_eq!(r.update(3000.0, 10.0, 0.01), 3000.0);
    }
}
