//! The five simulation scenarios of thesis Table 3.2 (setpoint 6 rad/s in every case), and the
//! measured "settled" instant they are timed from.
//!
//! **Settled** is measured, not assumed: a first, unloaded run of the same controller from rest
//! finds the first instant from which the bit speed stays within [`Settling::band`] (2 %) of
//! the setpoint for [`Settling::hold`] (2 s). The loaded run is identical to that run until the
//! load arrives, so "load 2 s after settling" means the load lands exactly when the 2 s hold has
//! been confirmed. A start-up that does not settle within [`Settling::horizon`] is reported as
//! not settled and timed from the horizon instead.
//!
//! **The load** is the weight on bit (`bit_rock.weight_on_bit`, with μ =
//! `bit_rock.friction_coefficient`); on a parameter set without WOB (the lab rig) it is a sudden
//! brake instead, as in the rig experiments. **The second load step** of
//! `closed_loop_load_2s_20s` is a WOB step: half the WOB at 2 s after settling, the full WOB at
//! 20 s after settling (brake: half force, then full force). It shows in the CSV's
//! `wob_command` column (and `wob`, or `brake_force`).
//!
//! Pure core: the caller writes files.

use super::metrics::{window_metrics, Metrics, StickSlipRule};
use super::record::Sample;
use super::run::{simulate, RunSpec, SimError};
pub use super::settling::{find_settling, settle_time, Settled, Settling, LOAD_DELAY};
use crate::control::{ControlStack, ControllerMode, ControllerParams, WobRegulationMode};
use crate::model::{BrakeCommand, DrillString, PlantParams};

/// Delay of the second load step after the start-up has settled [s] (Table 3.2).
pub const SECOND_STEP_DELAY: f64 = 20.0;
/// Setpoint of every scenario of Table 3.2 [rad/s].
pub const SCENARIO_SETPOINT: f64 = 6.0;
/// Time after the (last) load step before the metrics window opens [s].
pub const SCENARIO_TRANSIENT: f64 = 10.0;
/// Length of the metrics window [s]; the run ends with it.
pub const SCENARIO_WINDOW: f64 = 40.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feedback {
    /// The thesis's open loop: the constant voltage for the unloaded setpoint, no WOB regulation.
    OpenLoop,
    /// `controller.mode` of the parameters (or the one the caller chose).
    ClosedLoop,
}

impl Feedback {
    /// The name `drill_sim programme` prints.
    pub fn name(self) -> &'static str {
        match self {
            Feedback::OpenLoop => "open_loop",
            Feedback::ClosedLoop => "closed_loop",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadPlan {
    /// Start-up from rest, no load.
    None,
    /// Load [`LOAD_DELAY`] after settling.
    AfterSettling,
    /// Half the load at [`LOAD_DELAY`], the full load at [`SECOND_STEP_DELAY`] after settling.
    TwoSteps,
}

impl LoadPlan {
    /// The name `drill_sim programme` prints.
    pub fn name(self) -> &'static str {
        match self {
            LoadPlan::None => "none",
            LoadPlan::AfterSettling => "after_settling",
            LoadPlan::TwoSteps => "two_steps",
        }
    }

    /// The load steps: (delay after the start of the settled hold [s], fraction of the full
    /// load), in time order.
    pub fn steps(self) -> &'static [(f64, f64)] {
        match self {
            LoadPlan::None => &[],
            LoadPlan::AfterSettling => &[(LOAD_DELAY, 1.0)],
            LoadPlan::TwoSteps => &[(LOAD_DELAY, 0.5), (SECOND_STEP_DELAY, 1.0)],
        }
    }
}

/// One row of thesis Table 3.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scenario {
    pub name: &'static str,
    pub feedback: Feedback,
    pub load: LoadPlan,
    pub description: &'static str,
}

/// Table 3.2, in its order.
pub const SCENARIOS: [Scenario; 5] = [
    Scenario {
        name: "open_loop_load_2s",
        feedback: Feedback::OpenLoop,
        load: LoadPlan::AfterSettling,
        description: "open loop; load (WOB) applied 2 s after the start-up has settled",
    },
    Scenario {
        name: "open_loop_startup",
        feedback: Feedback::OpenLoop,
        load: LoadPlan::None,
        description: "open loop; start-up 0 -> setpoint, no load",
    },
    Scenario {
        name: "closed_loop_startup",
        feedback: Feedback::ClosedLoop,
        load: LoadPlan::None,
        description: "closed loop; start-up 0 -> setpoint, no load",
    },
    Scenario {
        name: "closed_loop_load_2s",
        feedback: Feedback::ClosedLoop,
        load: LoadPlan::AfterSettling,
        description: "closed loop; load (WOB) applied 2 s after the start-up has settled",
    },
    Scenario {
        name: "closed_loop_load_2s_20s",
        feedback: Feedback::ClosedLoop,
        load: LoadPlan::TwoSteps,
        description:
            "closed loop; half the WOB 2 s after settling, the full WOB 20 s after settling",
    },
];

/// The scenario called `name`.
pub fn scenario(name: &str) -> Option<&'static Scenario> {
    SCENARIOS.iter().find(|s| s.name == name)
}

/// What the load is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadKind {
    /// Weight on bit [N] (full value).
    Wob(f64),
    /// Sudden brake force [N] (full value).
    Brake(f64),
}

impl LoadKind {
    /// WOB from the parameters if they have any, else a sudden brake of `brake_force`.
    pub fn for_plant(p: &PlantParams, brake_force: f64) -> Self {
        if p.bit_rock_weight_on_bit > 0.0 {
            LoadKind::Wob(p.bit_rock_weight_on_bit)
        } else {
            LoadKind::Brake(brake_force)
        }
    }

    fn describe(self, fraction: f64) -> String {
        match self {
            LoadKind::Wob(w) => format!("WOB {} N", w * fraction),
            LoadKind::Brake(f) => format!("sudden brake {} N", f * fraction),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenarioConfig {
    /// [rad/s]
    pub setpoint: f64,
    pub settling: Settling,
    /// Time after the (last) load step before the metrics window opens [s].
    pub transient: f64,
    /// Length of the metrics window [s]; the run ends with it.
    pub window: f64,
    pub load: LoadKind,
    pub rule: StickSlipRule,
}

impl ScenarioConfig {
    /// Table 3.2's setpoint, default settling, a 10 s transient and a 40 s window.
    pub fn new(load: LoadKind) -> Self {
        Self {
            setpoint: SCENARIO_SETPOINT,
            settling: Settling::default(),
            transient: SCENARIO_TRANSIENT,
            window: SCENARIO_WINDOW,
            load,
            rule: StickSlipRule::default(),
        }
    }
}

/// A finished scenario.
#[derive(Debug, Clone)]
pub struct ScenarioRun {
    pub scenario: &'static Scenario,
    /// The controller that ran.
    pub controller: &'static str,
    pub settle: Settled,
    pub spec: RunSpec,
    /// Load events: (time [s], what).
    pub events: Vec<(f64, String)>,
    /// Start of the metrics window [s].
    pub window_from: f64,
    pub samples: Vec<Sample>,
    pub metrics: Metrics,
    pub stick_slip: bool,
    pub rule: StickSlipRule,
}

/// The controller parameters a scenario runs with: `cp` for closed loop; open loop (and no WOB
/// regulation) for the open-loop scenarios.
pub fn scenario_controller(sc: &Scenario, cp: &ControllerParams) -> ControllerParams {
    let mut cp = cp.clone();
    if sc.feedback == Feedback::OpenLoop {
        cp.mode = ControllerMode::OpenLoop;
        cp.wob_regulation.mode = WobRegulationMode::Off;
    }
    cp
}

/// Runs one scenario: the unloaded settling run, then the scenario's run.
pub fn run_scenario(
    sc: &'static Scenario,
    p: &PlantParams,
    cp: &ControllerParams,
    cfg: &ScenarioConfig,
) -> Result<ScenarioRun, SimError> {
    let cp = scenario_controller(sc, cp);
    let plant = DrillString::new(p);
    let mut stack = ControlStack::new(&cp, &plant);
    let mut spec = RunSpec::new(p, cfg.setpoint, 1.0);
    let settle = find_settling(&plant, &mut stack, &spec, &cfg.settling)?;
    let ts = settle.time;
    let mut events = Vec::new();
    let steps: Vec<(f64, f64)> = sc
        .load
        .steps()
        .iter()
        .map(|&(delay, fraction)| (ts + delay, fraction))
        .collect();
    // Start-ups are judged from settling on; loaded runs from the transient after the last step.
    let window_from = steps.last().map_or(ts, |&(t, _)| t + cfg.transient);
    spec.duration = window_from + cfg.window;
    for (i, &(t, fraction)) in steps.iter().enumerate() {
        events.push((t, cfg.load.describe(fraction)));
        match cfg.load {
            LoadKind::Wob(w) if i == 0 => {
                spec.load_at = Some(t);
                spec.weight_on_bit = w * fraction;
            }
            LoadKind::Wob(w) => spec.wob_steps.push((t, w * fraction)),
            LoadKind::Brake(f) => spec.brake_events.push((
                t,
                BrakeCommand::Sudden {
                    force: f * fraction,
                },
            )),
        }
    }
    let run = simulate(&plant, &mut stack, &spec)?;
    let metrics = window_metrics(
        &run.samples,
        window_from,
        f64::INFINITY,
        cfg.rule.stick_threshold,
    )
    .expect("the window is at least one control period long");
    Ok(ScenarioRun {
        scenario: sc,
        controller: stack.controller_name(),
        settle,
        spec,
        events,
        window_from,
        samples: run.samples,
        stick_slip: cfg.rule.applies(&metrics),
        metrics,
        rule: cfg.rule,
    })
}

impl ScenarioRun {
    /// The summary lines `drill_sim scenario` prints.
    pub fn summary(&self, settling: &Settling) -> String {
        let m = &self.metrics;
        let sp = self.spec.setpoint;
        let first_load = self.events.first().map_or(self.spec.duration, |e| e.0);
        let peak = self
            .samples
            .iter()
            .filter(|s| s.t < first_load)
            .map(|s| s.omega_bit)
            .fold(f64::NEG_INFINITY, f64::max);
        let settle = if self.settle.settled {
            format!(
                "settled at {:.3} s (|w_bit - setpoint| <= {}% for {} s)",
                self.settle.time,
                100.0 * settling.band,
                settling.hold
            )
        } else {
            format!(
                "NOT settled within {} s (|w_bit - setpoint| <= {}% for {} s); timed from {} s",
                settling.horizon,
                100.0 * settling.band,
                settling.hold,
                settling.horizon
            )
        };
        let loads = if self.events.is_empty() {
            "none".to_string()
        } else {
            self.events
                .iter()
                .map(|(t, what)| format!("{what} at {t:.3} s"))
                .collect::<Vec<_>>()
                .join(", then ")
        };
        format!(
            "scenario {}: {} controller, setpoint {sp} rad/s, mu {}, {:.3} s simulated\n\
             start-up: {settle}; peak bit speed before any load {peak:.3} rad/s ({:.2}x setpoint)\n\
             load: {loads}\n\
             window {:.3}..{:.3} s: bit speed min {:.3} max {:.3} mean {:.3} rad/s (max {:.2}x setpoint)\n\
             stick-slip severity (max-min)/(2 mean) = {:.3}; stick time (|w_bit| < {} rad/s) = {:.1} %\n\
             dominant frequency of w_bit (Hann, mean removed) = {:.3} Hz, amplitude {:.3} rad/s\n\
             max |motor torque| {:.4} N m, max |string torque| {:.4} N m\n\
             stick-slip: {} ({})",
            self.scenario.name,
            self.controller,
            self.spec.friction_coefficient,
            self.spec.duration,
            peak / sp,
            m.from,
            m.to,
            m.omega_min,
            m.omega_max,
            m.omega_mean,
            m.omega_max / sp,
            m.severity,
            self.rule.stick_threshold,
            100.0 * m.stick_fraction,
            m.dominant_frequency,
            m.dominant_amplitude,
            m.max_motor_torque,
            m.max_string_torque,
            if self.stick_slip { "yes" } else { "no" },
            self.rule.describe(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_time_needs_the_whole_hold_in_the_band() {
        let dt = 0.01;
        let s: Vec<Sample> = (0..1000)
            .map(|i| {
                let t = i as f64 * dt;
                // In band 1..2 s (too short), out at 2 s, in band from 3 s on.
                let w = if (1.0..2.0).contains(&t) || t >= 3.0 {
                    6.05
                } else {
                    5.0
                };
                Sample {
                    t,
                    omega_bit: w,
                    ..Default::default()
                }
            })
            .collect();
        let ts = settle_time(&s, 6.0, 0.02, 2.0).unwrap();
        assert!((ts - 3.0).abs() < 1e-9, "{ts}");
        assert_eq!(settle_time(&s, 6.0, 0.02, 8.0), None);
    }

    #[test]
    fn table_3_2_has_five_named_scenarios() {
        assert_eq!(SCENARIOS.len(), 5);
        for s in &SCENARIOS {
            assert_eq!(scenario(s.name), Some(s));
        }
        assert!(scenario("nope").is_none());
    }

    #[test]
    fn load_plans_step_after_settling_in_time_order() {
        assert!(LoadPlan::None.steps().is_empty());
        assert_eq!(LoadPlan::AfterSettling.steps(), &[(LOAD_DELAY, 1.0)]);
        let two = LoadPlan::TwoSteps.steps();
        assert_eq!(two.len(), 2);
        assert!(two[0].0 < two[1].0 && two[0].1 < two[1].1 && two[1].1 == 1.0);
    }
}
