//! Tuning the gain schedule by simulation (`sim::tune`) on the field string: the score's order,
//! the refinement's steps, and the check against the stiff PI.

use drill_core::control::ControllerParams;
use drill_core::model::{DrillString, PlantParams};
use drill_core::nodes::Model;
use drill_core::sim::map::Start;
use drill_core::sim::tune::{
    check_schedule, linear_design, refine, sim_score, RefineStep, Refinement, Score, TuneGrid,
    SECONDS_PER_SEVERITY,
};

fn field() -> (PlantParams, ControllerParams) {
    let m = Model::load(None, &[], "--param").unwrap();
    (m.plant_params(), m.controller_params())
}

fn score(
    unsettled: usize,
    stick_slip: usize,
    severity: f64,
    stall_time: f64,
    settle: f64,
) -> Score {
    Score {
        unsettled,
        stick_slip,
        stalls: usize::from(stall_time > 0.0),
        severity,
        stall_time,
        settle,
        settle_mean: settle,
    }
}

#[test]
fn unsettled_start_ups_then_stick_slip_then_cost_decide() {
    let s = score(0, 1, 2.0, 5.0, 15.0);
    assert_eq!(s.cost(), 2.0 + 20.0 / SECONDS_PER_SEVERITY);
    // Fewer unsettled start-ups wins whatever the rest.
    assert!(score(0, 3, 9.0, 50.0, 50.0).better_than(&score(1, 0, 0.0, 0.0, 0.0)));
    // Then fewer stick-slip cells.
    assert!(score(0, 0, 9.0, 50.0, 50.0).better_than(&score(0, 1, 0.0, 0.0, 0.0)));
    // Then the lower cost; a tie is no improvement.
    assert!(score(0, 1, 1.0, 5.0, 15.0).better_than(&s));
    assert!(!s.better_than(&s));
    assert!(!score(0, 1, 2.0, 15.0, 15.0).better_than(&s));
}

#[test]
fn conditions_run_mu_by_mu_over_the_setpoints() {
    let grid = TuneGrid {
        mus: vec![0.2, 0.3],
        setpoints: vec![5.0, 9.0, 13.0],
        wob: 1000.0,
    };
    let c: Vec<(f64, f64, f64)> = grid
        .conditions()
        .iter()
        .map(|c| (c.mu, c.omega, c.wob))
        .collect();
    assert_eq!(c.len(), 6);
    assert_eq!(c[0], (0.2, 5.0, 1000.0));
    assert_eq!(c[2], (0.2, 13.0, 1000.0));
    assert_eq!(c[3], (0.3, 5.0, 1000.0));
    let m = grid.map_grid();
    assert_eq!(
        (m.mus, m.setpoints, m.wobs),
        (grid.mus, grid.setpoints, vec![1000.0])
    );
}

#[test]
fn refinement_reports_every_breakpoint_and_never_loses_to_the_linear_design() {
    let (p, mut cp) = field();
    let plant = DrillString::new(&p);
    let grid = TuneGrid {
        mus: vec![0.3],
        setpoints: vec![5.0],
        wob: p.bit_rock_weight_on_bit,
    };
    let design = linear_design(&plant, &grid.conditions(), &mut cp);
    assert_eq!(design.breakpoints.len(), cp.schedule.breakpoints.len());
    for (i, (g, _, _)) in design.breakpoints.iter().enumerate() {
        assert_eq!(
            (cp.schedule.kp[i], cp.schedule.ki[i], cp.schedule.kd[i]),
            (g.kp, g.ki, g.kd)
        );
    }
    let mut steps = Vec::new();
    let how = Refinement {
        candidates: 1,
        passes: 1,
    };
    let best = refine(&p, &plant, &grid, how, &mut cp, |s| steps.push(*s)).unwrap();
    let RefineStep::Start(start) = steps[0] else {
        panic!("first step {:?}", steps[0])
    };
    assert_eq!(start, sim_score(&p, &linear(&p, &grid), &grid).unwrap());
    assert_eq!(steps.len(), 1 + cp.schedule.breakpoints.len());
    for (i, step) in steps[1..].iter().enumerate() {
        let RefineStep::Breakpoint {
            pass,
            index,
            breakpoint,
            ..
        } = *step
        else {
            panic!("step {step:?}")
        };
        assert_eq!(
            (pass, index, breakpoint),
            (1, i, cp.schedule.breakpoints[i])
        );
    }
    let RefineStep::Breakpoint {
        score: last,
        gains,
        index,
        ..
    } = steps[steps.len() - 1]
    else {
        unreachable!()
    };
    assert_eq!(best, last);
    assert_eq!(
        (gains.kp, gains.ki, gains.kd),
        (
            cp.schedule.kp[index],
            cp.schedule.ki[index],
            cp.schedule.kd[index]
        )
    );
    assert!(!start.better_than(&best), "{start} beat {best}");
    assert_eq!(
        best,
        sim_score(&p, &cp, &grid).unwrap(),
        "the schedule kept is not the one scored"
    );
}

/// The linear design alone, for the refinement's starting score.
fn linear(p: &PlantParams, grid: &TuneGrid) -> ControllerParams {
    let (_, mut cp) = field();
    linear_design(&DrillString::new(p), &grid.conditions(), &mut cp);
    cp
}

/// The field set's own schedule cures the stiff PI's stick-slip from rest at μ 0.2.
#[test]
fn the_field_schedule_cures_the_stiff_pi_from_rest() {
    let (p, cp) = field();
    let grid = TuneGrid {
        mus: vec![0.2],
        setpoints: vec![5.0, 9.0],
        wob: p.bit_rock_weight_on_bit,
    };
    let c = check_schedule(&p, &cp, &grid, Start::Rest).unwrap();
    assert_eq!(c.start, Start::Rest);
    assert_eq!((c.stiff_pi.len(), c.scheduled.len()), (2, 2));
    assert_eq!(
        c.sick(),
        vec![0, 1],
        "the stiff PI should stick and slip in every cell"
    );
    assert_eq!(c.cured().len(), 2);
    assert!(c.still().is_empty() && c.new_cells().is_empty());
    assert_eq!(c.cured_share(), 100.0);
    assert!(c.cured_but_stalled().iter().all(|m| m.stall_time > 0.0));
}

/// `drill_sim tune`'s steps as a request, its simulations handed out as jobs that name the
/// controller by its controls only, print the linear design, the very steps `refine` takes on
/// the same grid, the schedule it keeps and that schedule's check.
#[test]
fn the_request_hands_out_refines_trials_as_jobs_and_keeps_its_schedule() {
    use drill_core::sim::map::StickSlipRule;
    use drill_core::sim::tune_request::{
        check_line, design_report, schedule_report, step_report, TuneRequest,
    };
    let mut request = TuneRequest::new(Vec::new());
    request.mu = Some(vec![0.3]);
    request.setpoints = Some(vec![5.0]);
    request.refinement = Refinement {
        candidates: 1,
        passes: 1,
    };
    let mut lines = Vec::new();
    request
        .prepare()
        .unwrap()
        .run_local(&mut |s| lines.push(s.to_string()))
        .unwrap();

    let (p, mut cp) = field();
    let plant = DrillString::new(&p);
    let grid = TuneGrid {
        mus: vec![0.3],
        setpoints: vec![5.0],
        wob: p.bit_rock_weight_on_bit,
    };
    let design = linear_design(&plant, &grid.conditions(), &mut cp);
    let mut expected = vec![design_report(&design, 1, &cp)];
    let how = request.refinement;
    refine(&p, &plant, &grid, how, &mut cp, |s| {
        expected.push(step_report(s))
    })
    .unwrap();
    expected.push(schedule_report(&cp));
    expected.push(format!(
        "\ncheck by simulation ({}):",
        StickSlipRule::default().describe()
    ));
    for start in [Start::Loaded, Start::Rest] {
        expected.push(check_line(&check_schedule(&p, &cp, &grid, start).unwrap()));
    }
    assert_eq!(lines, expected);
}
