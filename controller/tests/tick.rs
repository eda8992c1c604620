//! The tick on synthetic states: posture debounce, blending, input safety, limits.

mod common;

use common::{PERIOD, controller, feed_safely, standing, tick, tilted};
use proptest::prelude::*;
use tinker_controller::TickInput;
use tinker_shared::messages::{WirePolicy, WirePosture, WireServoMode};
use tinker_shared::{NUM_JOINTS, RobotState};

#[test]
fn standing_robot_gets_the_nominal_pose_with_the_zero_policy() {
    let mut c = controller();
    for k in 1..=50 {
        let cmd = tick(&mut c, &standing(k));
        assert_eq!(cmd.mode, WireServoMode::Active as u32);
        assert_eq!(cmd.posture, WirePosture::Standing as u32);
        assert_eq!(cmd.state_seq, k);
        assert_eq!(cmd.q_target, tinker_shared::joints::nominal_pose());
        assert!(cmd.kp.iter().all(|&kp| kp == 100.0));
    }
}

#[test]
fn fallen_on_the_third_tick_blend_monotone_back_after_three() {
    let mut c = controller();
    let mut k = 1;
    for _ in 0..10 {
        tick(&mut c, &standing(k));
        k += 1;
    }
    // Raw fallen (40° tilt): the posture switches exactly on the 3rd consecutive tick.
    let mut postures = Vec::new();
    for _ in 0..3 {
        postures.push(tick(&mut c, &tilted(k, 40.0)).posture);
        k += 1;
    }
    let s = WirePosture::Standing as u32;
    let f = WirePosture::Fallen as u32;
    assert_eq!(postures, vec![s, s, f]);
    // Blend from BSKN to FRN over the 20-tick window: monotone, reaching 1 at the end.
    let mut blends = vec![];
    let mut policies = vec![];
    // The switching tick already carried the first blend step.
    for _ in 0..25 {
        let cmd = tick(&mut c, &tilted(k, 40.0));
        blends.push(cmd.blend);
        policies.push(cmd.active_policy);
        k += 1;
    }
    assert!(blends.windows(2).all(|w| w[1] >= w[0]), "{blends:?}");
    assert_eq!(*blends.last().unwrap(), 1.0);
    assert!(blends[0] < 1.0 && blends[0] > 0.0, "{blends:?}");
    assert!(policies.iter().all(|&p| p == WirePolicy::Frn as u32));
    // One standing tick among fallen ones changes nothing; three in a row switch back.
    tick(&mut c, &standing(k));
    k += 1;
    assert_eq!(tick(&mut c, &tilted(k, 40.0)).posture, f);
    k += 1;
    let back: Vec<u32> = (0..3)
        .map(|i| tick(&mut c, &standing(k + i)).posture)
        .collect();
    assert_eq!(back, vec![f, f, s]);
    assert_eq!(c.stats().posture_switches, 2);
}

#[test]
fn with_a_rise_rule_the_fallen_network_keeps_the_robot_until_it_is_upright() {
    use tinker_controller::posture::{FALL_HEIGHT_M, FALL_TILT_DEG, RiseRule};
    use tinker_controller::{Controller, TickConfig, ZeroPolicy};
    let rise = RiseRule::new(FALL_TILT_DEG - 5.0, FALL_HEIGHT_M).unwrap();
    let between = FALL_TILT_DEG - 3.0; // not a fall, not up again
    let (down, up) = (FALL_TILT_DEG + 15.0, rise.tilt_deg - 5.0);
    let config = TickConfig {
        rise,
        settle_ticks: 0,
        ..TickConfig::default()
    };
    let mut c = Controller::new(config, Box::new(ZeroPolicy), Box::new(ZeroPolicy));
    let mut k = 1;
    let mut run = |c: &mut Controller, deg: f64, n: u64, broken: bool| {
        let mut last = None;
        for _ in 0..n {
            let mut s = tilted(k, deg);
            if broken {
                s.joint_q[2] = f64::NAN;
            }
            last = Some(tick(c, &s));
            k += 1;
        }
        last.unwrap()
    };
    let (s, f) = (WirePosture::Standing as u32, WirePosture::Fallen as u32);
    // Between the lines is not a fall from standing (the paper's rule)...
    assert_eq!(run(&mut c, between, 10, false).posture, s);
    run(&mut c, down, 5, false);
    // ...but not up again either once fallen: the FRN keeps the robot.
    let held = run(&mut c, between, 30, false);
    assert_eq!(held.posture, f);
    assert_eq!(held.active_policy, WirePolicy::Frn as u32);
    // A data outage does not reset a fallen robot to standing between the lines.
    run(&mut c, between, 4, true);
    let resumed = run(&mut c, between, 5, false);
    assert_eq!(
        resumed.posture, f,
        "resumed by the rise rule, not the fall rule"
    );
    // Below the rise line for three ticks: standing, the BSKN's turn.
    let back = run(&mut c, up, 3, false);
    assert_eq!(back.posture, s);
    assert_eq!(back.active_policy, WirePolicy::Bskn as u32);
    assert_eq!(c.stats().posture_switches, 2);
}

#[test]
fn after_a_get_up_the_frn_keeps_the_robot_for_the_settle_then_hands_over() {
    use tinker_controller::{Controller, TickConfig, ZeroPolicy};
    let config = TickConfig {
        settle_ticks: 30,
        ..TickConfig::default()
    };
    let settle = config.settle_ticks as usize;
    let blend = config.blend_ticks as usize;
    let mut c = Controller::new(config, Box::new(ZeroPolicy), Box::new(ZeroPolicy));
    let mut k = 1;
    let mut run = |c: &mut Controller, deg: f64, n: usize| {
        (0..n)
            .map(|_| {
                let cmd = tick(c, &tilted(k, deg));
                k += 1;
                cmd
            })
            .collect::<Vec<_>>()
    };
    let (s, f) = (WirePosture::Standing as u32, WirePosture::Fallen as u32);
    let (bskn, frn) = (WirePolicy::Bskn as u32, WirePolicy::Frn as u32);
    run(&mut c, 0.0, 10);
    assert_eq!(run(&mut c, 90.0, 40).last().unwrap().posture, f);
    // Up again on the third upright tick: the posture says standing from there on, and the
    // FRN acts alone for the settle, then the blend hands over to the BSKN.
    let up = run(&mut c, 0.0, 2 + settle + blend + 5);
    assert!(up[..2].iter().all(|cmd| cmd.posture == f));
    let up = &up[2..];
    assert!(up.iter().all(|cmd| cmd.posture == s));
    assert!(
        up[..settle]
            .iter()
            .all(|cmd| cmd.active_policy == frn && cmd.blend == 1.0),
        "the settle is the FRN's alone"
    );
    let handing = &up[settle..settle + blend];
    assert!(handing.iter().all(|cmd| cmd.active_policy == bskn));
    assert!(handing[0].blend > 0.0 && handing[0].blend < 1.0);
    assert!(handing.windows(2).all(|w| w[1].blend >= w[0].blend));
    assert!(up[settle + blend..].iter().all(|cmd| cmd.blend == 1.0));
    assert_eq!(c.stats().posture_switches, 2);
    // A re-fall during the settle: the FRN goes on, nothing to blend from.
    run(&mut c, 90.0, 40);
    run(&mut c, 0.0, 3 + settle / 2);
    let again = run(&mut c, 90.0, 3 + blend);
    assert!(again.iter().all(|cmd| cmd.active_policy == frn));
    assert_eq!(again[2].posture, f);
    assert!(
        again.iter().all(|cmd| cmd.blend == 1.0),
        "no switch from the FRN to itself"
    );
}

#[test]
fn low_torso_counts_as_fallen() {
    let mut c = controller();
    let mut last = 0;
    for k in 1..=5 {
        let mut s = standing(k);
        s.base_height = 0.15;
        last = tick(&mut c, &s).posture;
    }
    assert_eq!(last, WirePosture::Fallen as u32);
}

#[test]
fn three_bad_ticks_command_damping_and_good_data_resumes() {
    let mut c = controller();
    let mut k = 1;
    for _ in 0..5 {
        tick(&mut c, &standing(k));
        k += 1;
    }
    let mut modes = vec![];
    for _ in 0..4 {
        let mut s = standing(k);
        s.joint_q[2] = f64::NAN;
        modes.push(tick(&mut c, &s).mode);
        k += 1;
    }
    let a = WireServoMode::Active as u32;
    let d = WireServoMode::Damping as u32;
    assert_eq!(modes, vec![a, a, d, d]);
    assert_eq!(c.stats().rejected.non_finite, 4);
    let cmd = tick(&mut c, &standing(k));
    assert_eq!(cmd.mode, a);
    assert!(cmd.q_target.iter().all(|v| v.is_finite()));
}

#[test]
fn stale_and_wrong_layout_states_are_rejected_and_counted() {
    let mut c = controller();
    let s = standing(1);
    tick(&mut c, &s);
    // The same sample 5 periods later is stale.
    let cmd = c.tick(&TickInput {
        state: Some(&s),
        now_ns: s.publish_time_ns + 5 * PERIOD,
        tick: 6,
        missed_ticks: 0,
    });
    assert_eq!(c.stats().rejected.stale, 1);
    assert!(cmd.q_target.iter().all(|v| v.is_finite()));
    let mut bad = standing(7);
    bad.layout_version = 99;
    tick(&mut c, &bad);
    assert_eq!(c.stats().rejected.layout, 1);
    // No state at all from the start: Missing, then Damping after 3.
    let mut c = controller();
    let cmd = c.tick(&TickInput {
        state: None,
        now_ns: 0,
        tick: 0,
        missed_ticks: 0,
    });
    assert_eq!(c.stats().rejected.missing, 1);
    assert_eq!(
        cmd.mode,
        WireServoMode::Damping as u32,
        "no data yet: damping"
    );
}

fn arb_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -3.0f64..3.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => any::<f64>(),
    ]
}

fn arb_state() -> impl Strategy<Value = RobotState> {
    (
        proptest::array::uniform4(arb_f64()),
        proptest::array::uniform3(arb_f64()),
        proptest::collection::vec(arb_f64(), 30),
        arb_f64(),
        any::<u32>(),
        any::<u64>(),
        prop_oneof![Just(tinker_shared::LAYOUT_VERSION), any::<u32>()],
    )
        .prop_map(|(quat, gyro, joints, height, flags, seq, layout)| {
            let mut s = RobotState::zeroed();
            s.imu_orientation = quat;
            s.imu_gyro = gyro;
            s.joint_q.copy_from_slice(&joints[0..10]);
            s.joint_dq.copy_from_slice(&joints[10..20]);
            s.joint_tau.copy_from_slice(&joints[20..30]);
            s.base_height = height;
            s.flags = flags;
            s.seq = seq;
            s.layout_version = layout;
            s.publish_time_ns = seq.min(u64::MAX / 2);
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn any_state_sequence_gives_finite_commands_within_limits(
        states in proptest::collection::vec(arb_state(), 1..40),
    ) {
        let mut c = controller();
        // Start from a good state so the tick has a pose to hold, then feed anything.
        tick(&mut c, &standing(1));
        feed_safely(&mut c, &states);
    }
}

#[test]
fn rate_limit_bounds_the_change_per_tick() {
    let mut c = controller();
    // Start with the measured pose far from the nominal: targets approach it at <= 0.2 rad/tick.
    let mut s = standing(1);
    s.joint_q = [0.0; NUM_JOINTS];
    let mut prev = tick(&mut c, &s).q_target;
    for k in 2..30 {
        let mut s = standing(k);
        s.joint_q = [0.0; NUM_JOINTS];
        let cmd = tick(&mut c, &s);
        for i in 0..NUM_JOINTS {
            assert!((cmd.q_target[i] - prev[i]).abs() <= 0.2 + 1e-12);
        }
        prev = cmd.q_target;
    }
    assert_eq!(prev, tinker_shared::joints::nominal_pose());
    assert!(c.stats().rate_limited > 0);
}

/// A policy stuck on one action (an FRN the get-up retry must interrupt, a filter's input).
struct Constant(f32);

impl tinker_controller::Policy for Constant {
    fn name(&self) -> &str {
        "constant"
    }
    fn act(
        &mut self,
        _: &[f32; tinker_controller::observation::OBS_DIM],
        a: &mut [f32; NUM_JOINTS],
    ) {
        a.fill(self.0);
    }
}

#[test]
fn a_get_up_that_does_not_come_is_retried_from_the_crouch() {
    use tinker_controller::retry::GetUpRetry;
    use tinker_controller::{Controller, TickConfig, ZeroPolicy};
    let retry = GetUpRetry::default();
    let lying = |retry| {
        let config = TickConfig {
            getup_retry: retry,
            ..TickConfig::default()
        };
        let mut c = Controller::new(config, Box::new(ZeroPolicy), Box::new(Constant(1.0)));
        let cmds: Vec<_> = (1..=1200).map(|k| tick(&mut c, &tilted(k, 90.0))).collect();
        (cmds, c.stats().getup_retries)
    };
    let (with, retries) = lying(Some(retry));
    let (without, none) = lying(None);
    assert_eq!(none, 0);
    // Fallen from the first tick (a controller starts from the measured posture); the first
    // retry 500 ticks later, the second 500 after its end.
    let fallen_at = with
        .iter()
        .position(|c| c.posture == WirePosture::Fallen as u32)
        .unwrap();
    assert_eq!(fallen_at, 0);
    assert_eq!(retries, 2);
    let first = fallen_at + retry.after_ticks as usize;
    let end_of_first = first + retry.relax_ticks as usize;
    // Until the retry the two runs are the same tick for tick…
    assert!(
        with[..first]
            .iter()
            .zip(&without[..first])
            .all(|(a, b)| a.q_target == b.q_target)
    );
    // …then the FRN's action is let go: by the relax's last tick the targets are back near
    // where a zero action puts them (the recovery oscillator's crouch), while the run without
    // the retry holds its pose.
    let away = |c: &tinker_shared::JointCommand| {
        let zero = &tinker_shared::joints::nominal_pose(); // where a zero action puts them
        c.q_target
            .iter()
            .zip(zero)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
    };
    assert!(away(&with[end_of_first - 1]) < 0.2 * away(&with[first - 1]));
    assert_eq!(without[end_of_first].q_target, without[first - 1].q_target);
    // Then the FRN acts again, and its pose returns.
    let back = end_of_first + 200;
    assert!((away(&with[back]) - away(&without[back])).abs() < 1e-6);
    // A robot that stands up in time is never retried.
    let mut c = tinker_controller::Controller::new(
        TickConfig::default(),
        Box::new(ZeroPolicy),
        Box::new(Constant(1.0)),
    );
    for k in 1..=2000 {
        let s = if k % 400 < 300 {
            tilted(k, 90.0)
        } else {
            standing(k)
        };
        tick(&mut c, &s);
    }
    assert_eq!(c.stats().getup_retries, 0);
}

/// A BSKN that keeps the last observation it was shown and reads `layout`.
struct Seeing {
    layout: tinker_controller::observation::ObservationLayout,
    seen: std::sync::Arc<std::sync::Mutex<Vec<f32>>>,
}

impl tinker_controller::Policy for Seeing {
    fn name(&self) -> &str {
        "seeing"
    }
    fn act(
        &mut self,
        obs: &[f32; tinker_controller::observation::OBS_DIM],
        a: &mut [f32; NUM_JOINTS],
    ) {
        *self.seen.lock().unwrap() = obs.to_vec();
        a.fill(0.0);
    }
    fn layout(&self) -> tinker_controller::observation::ObservationLayout {
        self.layout
    }
}

/// Five ticks of `scene` with a [`Seeing`] BSKN reading `layout`: the last tick's plan and
/// the observation the BSKN was shown.
fn plan_and_observation(
    config: tinker_controller::TickConfig,
    layout: tinker_controller::observation::ObservationLayout,
    scene: impl Fn(u64) -> RobotState,
) -> (tinker_controller::plan::Plan, Vec<f32>) {
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let bskn = Seeing {
        layout,
        seen: seen.clone(),
    };
    let mut c = tinker_controller::Controller::new(
        config,
        Box::new(bskn),
        Box::new(tinker_controller::ZeroPolicy),
    );
    for k in 1..=5 {
        tick(&mut c, &scene(k));
    }
    let plan = c.last_plan().expect("the plan is on and the ball seen");
    let obs = seen.lock().unwrap().clone();
    (plan, obs)
}

#[test]
fn a_planned_bskn_sees_the_ball_and_the_plan_block_an_older_one_the_target_for_the_ball() {
    use tinker_controller::TickConfig;
    use tinker_controller::observation::{BASE_OBS_DIM, ObservationLayout};
    use tinker_controller::plan::Phase;
    use tinker_shared::messages::state_flags;
    // The ball 1 m ahead, the attacked goal behind the robot: the robot is on the wrong side.
    let scene = |k| {
        let mut s = standing(k);
        s.flags |= state_flags::BALL_VALID;
        s.ball_position = [1.0, 0.0];
        s.ball_velocity = [0.2, 0.0];
        s.target_goal = [-2.0, 0.0];
        s.own_goal = [4.0, 0.0];
        s
    };
    let run = |layout| plan_and_observation(TickConfig::default(), layout, scene);
    let (plan, planned) = run(ObservationLayout::Planned);
    assert_eq!(plan.phase, Phase::GoAround);
    assert_eq!(planned[41..43], [1.0, 0.0], "the ball where it is");
    assert_eq!(planned[43], 0.2f32, "moving as it moves");
    let block = &planned[BASE_OBS_DIM..];
    assert_eq!(block[0..2], [plan.target[0] as f32, plan.target[1] as f32]);
    assert_eq!(
        block[4..6],
        [plan.kick_dir[0] as f32, plan.kick_dir[1] as f32]
    );
    assert_eq!(block[6..10], [0.0, 0.0, 1.0, 1.0], "go-around, valid");
    let (_, older) = run(ObservationLayout::Base);
    assert_eq!(
        older[41..45],
        [plan.target[0] as f32, plan.target[1] as f32, 0.0, 0.0],
        "the target at rest in place of the ball"
    );
    assert!(older[BASE_OBS_DIM..].iter().all(|v| *v == 0.0));
}

#[test]
fn with_the_opponent_at_the_ball_first_the_bskn_is_shown_the_guard_point() {
    use tinker_controller::TickConfig;
    use tinker_controller::observation::ObservationLayout;
    use tinker_controller::plan::Phase;
    use tinker_shared::messages::state_flags;
    // The ball 1 m ahead on the way to the attacked goal, the opponent 0.3 m beyond it.
    let scene = |k, opponent_seen: bool| {
        let mut s = standing(k);
        s.flags |= state_flags::BALL_VALID;
        s.ball_position = [1.0, 0.0];
        s.target_goal = [3.0, 0.0];
        s.own_goal = [-3.0, 0.0];
        s.opponent_position = [1.3, 0.0];
        if opponent_seen {
            s.flags |= state_flags::OPPONENT_VALID;
        }
        s
    };
    let run = |config, opponent_seen| {
        plan_and_observation(config, ObservationLayout::Base, |k| scene(k, opponent_seen))
    };
    let giving_way = TickConfig::default();
    assert_eq!(
        giving_way.plan.and_then(|p| p.give_way),
        Some(tinker_controller::plan::GiveWay::default()),
        "on by default"
    );
    let (plan, obs) = run(giving_way.clone(), true);
    assert_eq!(plan.phase, Phase::GiveWay);
    // 0.8 m back toward the own goal, 0.4 m aside (the robot on the line: the right side).
    assert!((plan.target[0] - 0.2).abs() < 1e-9 && (plan.target[1] + 0.4).abs() < 1e-9);
    assert_eq!(
        obs[41..45],
        [plan.target[0] as f32, plan.target[1] as f32, 0.0, 0.0],
        "the guard point at rest in place of the ball"
    );
    // Unseen, or with giving way off, the robot kicks.
    let (plan, _) = run(giving_way, false);
    assert_eq!(plan.phase, Phase::Kick);
    let mut off = TickConfig::default();
    off.plan.as_mut().unwrap().give_way = None;
    let (plan, _) = run(off, true);
    assert_eq!(plan.phase, Phase::Kick);
}

#[test]
fn the_get_up_has_its_own_action_filter_and_the_walk_keeps_its_own() {
    use tinker_controller::{Controller, TickConfig};
    let config = TickConfig {
        action_filter: 0.9,
        getup_action_filter: 0.6,
        ..TickConfig::default()
    };
    let mut c = Controller::new(config, Box::new(Constant(0.5)), Box::new(Constant(0.5)));
    // Each tick closes the gap to the action by the active policy's α: 0.9 standing (the
    // walk's), 0.6 once fallen (the FRN's, the blend window included).
    let mut gap = 0.5;
    let mut k = 1;
    let mut step = |c: &mut Controller, deg: f64| {
        let cmd = tick(c, &tilted(k, deg));
        k += 1;
        let new_gap = 0.5 - c.filtered_action()[0];
        let ratio = new_gap / gap;
        gap = new_gap;
        (cmd.active_policy, ratio)
    };
    for _ in 0..10 {
        let (policy, ratio) = step(&mut c, 0.0);
        assert_eq!(policy, WirePolicy::Bskn as u32);
        assert!((ratio - 0.9).abs() < 1e-9, "{ratio}");
    }
    let mut fallen_ticks = 0;
    for _ in 0..20 {
        let (policy, ratio) = step(&mut c, 90.0);
        let alpha = if policy == WirePolicy::Frn as u32 {
            fallen_ticks += 1;
            0.6
        } else {
            0.9
        };
        assert!((ratio - alpha).abs() < 1e-9, "{ratio} on {policy}");
    }
    assert!(
        fallen_ticks >= 17,
        "the FRN's turn came on the third fallen tick"
    );
}

#[test]
fn a_recording_made_before_the_get_up_filter_replays_with_the_papers_one() {
    use tinker_controller::TickConfig;
    let config = TickConfig {
        getup_action_filter: 0.7,
        ..TickConfig::default()
    };
    let mut json = serde_json::to_value(&config).unwrap();
    assert_eq!(json["getup_action_filter"], 0.7);
    json.as_object_mut().unwrap().remove("getup_action_filter");
    let old: TickConfig = serde_json::from_value(json).unwrap();
    assert_eq!(old.getup_action_filter, 0.9);
    assert_eq!(old.action_filter, config.action_filter);
}

#[test]
fn the_frn_ticks_carry_the_get_ups_damping_and_the_walks_the_walks() {
    use tinker_controller::{Controller, TickConfig};
    let config = TickConfig {
        kd: [3.0; 5],
        getup_kd: [1.0; 5],
        blend_ticks: 4,
        ..TickConfig::default()
    };
    let mut c = Controller::new(config, Box::new(Constant(0.5)), Box::new(Constant(0.5)));
    let mut k = 1;
    for _ in 0..10 {
        let cmd = tick(&mut c, &tilted(k, 0.0));
        k += 1;
        assert_eq!(cmd.active_policy, WirePolicy::Bskn as u32);
        assert_eq!(cmd.kd, [3.0; NUM_JOINTS]);
    }
    // Fallen: the FRN's turn on the third tick, then a 4-tick blend to its damping.
    let mut seen = Vec::new();
    for _ in 0..12 {
        let cmd = tick(&mut c, &tilted(k, 90.0));
        k += 1;
        assert!(cmd.kd.iter().all(|&d| d == cmd.kd[0]), "{:?}", cmd.kd);
        let expected = if cmd.active_policy == WirePolicy::Frn as u32 {
            3.0 + (1.0 - 3.0) * cmd.blend
        } else {
            3.0
        };
        assert!(
            (cmd.kd[0] - expected).abs() < 1e-12,
            "{} at blend {}",
            cmd.kd[0],
            cmd.blend
        );
        seen.push(cmd.kd[0]);
    }
    assert_eq!(seen.last(), Some(&1.0), "{seen:?}");
    assert!(
        seen.iter().any(|&d| d > 1.0 && d < 3.0),
        "blended: {seen:?}"
    );
}

#[test]
fn a_recording_made_before_the_get_up_damping_replays_with_the_walks() {
    use tinker_controller::TickConfig;
    let config = TickConfig {
        getup_kd: [1.5; 5],
        ..TickConfig::default()
    };
    let mut json = serde_json::to_value(&config).unwrap();
    json.as_object_mut().unwrap().remove("getup_kd");
    let old: TickConfig = serde_json::from_value(json).unwrap();
    assert_eq!(old.getup_kd, [3.0; 5]);
    assert_eq!(old.kd, config.kd);
}

#[test]
fn a_commanded_walk_reads_the_laws_command_of_the_plan_and_no_exteroception() {
    use tinker_controller::TickConfig;
    use tinker_controller::observation::{COMMANDED_DIM, EXTERO_START, ObservationLayout};
    use tinker_controller::walk_command::WalkCommand;
    use tinker_shared::messages::state_flags;
    // The ball 1 m ahead and to the left, the attacked goal beyond it.
    let scene = |k| {
        let mut s = standing(k);
        s.flags |= state_flags::BALL_VALID;
        s.ball_position = [1.0, 0.4];
        s.target_goal = [4.0, 0.0];
        s.own_goal = [-2.0, 0.0];
        s
    };
    let config = TickConfig::default();
    let (plan, seen) = plan_and_observation(config.clone(), ObservationLayout::Commanded, scene);
    let want = config.walk.command(&plan, [1.0, 0.4]);
    assert_ne!(want, WalkCommand::default(), "the ball is to be walked to");
    assert_eq!(
        seen[EXTERO_START..COMMANDED_DIM],
        [want.forward as f32, want.lateral as f32, want.turn as f32]
    );
    assert!(
        seen[COMMANDED_DIM..].iter().all(|v| *v == 0.0),
        "no ball, goals or plan block"
    );
}

#[test]
fn a_commanded_walk_follows_a_given_command_clamped_and_stands_without_a_ball() {
    use tinker_controller::TickConfig;
    use tinker_controller::observation::{EXTERO_START, ObservationLayout};
    use tinker_controller::walk_command::WalkCommand;
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let walk = Seeing {
        layout: ObservationLayout::Commanded,
        seen: seen.clone(),
    };
    let mut c = tinker_controller::Controller::new(
        TickConfig::default(),
        Box::new(walk),
        Box::new(tinker_controller::ZeroPolicy),
    );
    // No ball seen, no command given: stand (step) in place.
    for k in 1..=3 {
        tick(&mut c, &standing(k));
    }
    assert_eq!(c.last_walk_command(), Some(WalkCommand::default()));
    assert_eq!(
        seen.lock().unwrap()[EXTERO_START..EXTERO_START + 3],
        [0.0; 3]
    );
    // A trainer's command, beyond the range on every axis and one part not finite.
    c.set_walk_command(Some(WalkCommand {
        forward: 2.0,
        lateral: -1.0,
        turn: f64::NAN,
    }));
    tick(&mut c, &standing(4));
    let range = TickConfig::default().walk.range;
    let got = c.last_walk_command().expect("a commanded network read one");
    assert_eq!(
        (got.forward, got.lateral, got.turn),
        (range.forward_max, -range.lateral_max, 0.0)
    );
    assert_eq!(
        seen.lock().unwrap()[EXTERO_START..EXTERO_START + 3],
        [got.forward as f32, got.lateral as f32, 0.0]
    );
}
