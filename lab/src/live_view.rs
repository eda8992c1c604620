//! The live top-down view of a match in a terminal (ratatui): the field with its goals, both
//! robots with their headings, the ball, the score, each robot's posture and network, and the
//! planned approach of each walking robot (its point to walk to, a `+`, and the kick line from
//! the ball) — recomputed from the snapshot with the controller's own pure planner, not carried
//! on the wire — redrawn several times a second from the simulator's `view {json}` lines.
//! Other lines the processes print (warnings) go to a log pane instead of scribbling over the
//! picture.
//!
//! `q`, Esc or Ctrl-C stops the match (the terminal is in raw mode, so Ctrl-C arrives as a key,
//! not a signal).

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ratatui::DefaultTerminal;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyModifiers};
use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Style};
use ratatui::text::Line as TextLine;
use ratatui::widgets::canvas::{Canvas, Circle, Line, Points, Rectangle};
use ratatui::widgets::{Block, Paragraph};
use tinker_controller::plan::{PlanConfig, Scene, field_plan};
use tinker_shared::messages::{WirePolicy, WirePosture};
use tinker_sim::soccer::match_hook::{VIEW_PREFIX, ViewSnapshot};
use tinker_sim::{FieldSpec, GoalSide};

/// Log lines kept for the log pane.
const LOG_LINES: usize = 4;
const ROBOT_COLOURS: [Color; 2] = [Color::Cyan, Color::Magenta];
/// Length of the kick line drawn from the ball, m (the `.rrd` recording draws the same).
pub(crate) const KICK_LINE_M: f64 = 0.6;

/// What the readers have seen: the newest snapshot and the last log lines.
#[derive(Default)]
pub struct Feed {
    pub snapshot: Option<ViewSnapshot>,
    pub log: VecDeque<String>,
}

/// Reads a child's stderr on a thread: view lines into the feed's snapshot, the rest into its
/// log.
pub fn follow(stream: impl Read + Send + 'static, feed: Arc<Mutex<Feed>>) {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            let Ok(mut f) = feed.lock() else { break };
            match line.strip_prefix(VIEW_PREFIX) {
                Some(json) => {
                    if let Ok(s) = serde_json::from_str::<ViewSnapshot>(json) {
                        f.snapshot = Some(s);
                    }
                }
                None => {
                    if f.log.len() == LOG_LINES {
                        f.log.pop_front();
                    }
                    f.log.push_back(line);
                }
            }
        }
    });
}

/// The terminal while the view is up; restored when dropped, whatever happened.
pub struct LiveView {
    terminal: DefaultTerminal,
    /// The controllers' planner settings (None: they play without the plan; none is drawn).
    plan: Option<PlanConfig>,
}

impl LiveView {
    pub fn start(plan: Option<PlanConfig>) -> std::io::Result<Self> {
        Ok(Self {
            terminal: ratatui::try_init()?,
            plan,
        })
    }

    /// Draws the feed; returns true if the user asked to stop.
    pub fn frame(&mut self, feed: &Mutex<Feed>) -> std::io::Result<bool> {
        let (snapshot, log) = match feed.lock() {
            Ok(f) => (
                f.snapshot.clone(),
                f.log.iter().cloned().collect::<Vec<_>>(),
            ),
            Err(_) => (None, Vec::new()),
        };
        let plan = self.plan;
        self.terminal.draw(|frame| {
            let [field_area, status_area, log_area] = Layout::vertical([
                Constraint::Min(8),
                Constraint::Length(3),
                Constraint::Length(LOG_LINES as u16 + 2),
            ])
            .areas(frame.area());
            frame.render_widget(field(snapshot.as_ref(), plan.as_ref()), field_area);
            frame.render_widget(status(snapshot.as_ref()), status_area);
            let lines: Vec<TextLine> = log.into_iter().map(TextLine::from).collect();
            frame.render_widget(
                Paragraph::new(lines).block(Block::bordered().title(" log ")),
                log_area,
            );
        })?;
        while event::poll(Duration::ZERO)? {
            if let Event::Key(k) = event::read()? {
                let ctrl_c =
                    k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL);
                if ctrl_c || matches!(k.code, KeyCode::Char('q') | KeyCode::Esc) {
                    return Ok(true);
                }
            }
        }
        Ok(false)
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        ratatui::restore();
    }
}

/// The field, goals, ball and robots (and with `plan`, each walking robot's plan), x to the
/// right toward the goal robot 0 attacks.
fn field<'a>(
    s: Option<&'a ViewSnapshot>,
    plan: Option<&'a PlanConfig>,
) -> Canvas<'a, impl Fn(&mut ratatui::widgets::canvas::Context<'_>)> {
    let [length, width] = s.map_or([6.0, 4.0], |s| s.field);
    let spec = FieldSpec {
        length,
        width,
        ..FieldSpec::default()
    };
    let (hx, hy) = (length / 2.0, width / 2.0);
    Canvas::default()
        .block(Block::bordered().title(" Tinker 1v1 — q quits "))
        .x_bounds([-hx - spec.goal_depth - 0.1, hx + spec.goal_depth + 0.1])
        .y_bounds([-hy - 0.1, hy + 0.1])
        .paint(move |ctx| {
            ctx.draw(&Rectangle::new(-hx, -hy, length, width, Color::Green));
            ctx.draw(&Line::new(0.0, -hy, 0.0, hy, Color::DarkGray));
            ctx.draw(&Circle::new(0.0, 0.0, 0.5, Color::DarkGray));
            for (side, colour) in [(1.0, ROBOT_COLOURS[0]), (-1.0, ROBOT_COLOURS[1])] {
                // The goal robot 0 attacks (east) in its colour, the other in robot 1's.
                let x0 = if side > 0.0 {
                    hx
                } else {
                    -hx - spec.goal_depth
                };
                ctx.draw(&Rectangle::new(
                    x0,
                    -spec.goal_width / 2.0,
                    spec.goal_depth,
                    spec.goal_width,
                    colour,
                ));
            }
            let Some(s) = s else { return };
            ctx.layer();
            for (i, r) in s.robots.iter().enumerate() {
                let colour = if r.posture == WirePosture::Fallen as u32 {
                    Color::Red
                } else {
                    ROBOT_COLOURS[i % 2]
                };
                ctx.draw(&Circle::new(r.xy[0], r.xy[1], 0.12, colour));
                let (sy, cy) = r.yaw.sin_cos();
                ctx.draw(&Line::new(
                    r.xy[0],
                    r.xy[1],
                    r.xy[0] + 0.3 * cy,
                    r.xy[1] + 0.3 * sy,
                    colour,
                ));
                ctx.print(r.xy[0] + 0.15, r.xy[1] + 0.15, format!("{i}"));
            }
            if let Some(cfg) = plan {
                for (i, r) in s.robots.iter().enumerate() {
                    if r.policy != WirePolicy::Bskn as u32 {
                        continue;
                    }
                    let side = GoalSide::attacked_by(i);
                    let scene = Scene {
                        ball: s.ball,
                        target_goal: spec.goal_centre(side),
                        own_goal: spec.goal_centre(side.other()),
                        // Two robots on the field: the other one.
                        opponent: (i < 2).then(|| s.robots.get(1 - i)).flatten().map(|o| o.xy),
                    };
                    let p = field_plan(r.xy, &scene, cfg);
                    let colour = ROBOT_COLOURS[i % 2];
                    ctx.draw(&Line::new(
                        s.ball[0],
                        s.ball[1],
                        s.ball[0] + KICK_LINE_M * p.kick_dir[0],
                        s.ball[1] + KICK_LINE_M * p.kick_dir[1],
                        colour,
                    ));
                    ctx.print(p.target[0], p.target[1], "+");
                }
            }
            ctx.draw(&Points::new(&[(s.ball[0], s.ball[1])], Color::Yellow));
            ctx.draw(&Circle::new(s.ball[0], s.ball[1], 0.07, Color::Yellow));
        })
}

/// Score, time and each robot's posture and network.
fn status(s: Option<&ViewSnapshot>) -> Paragraph<'static> {
    let text = match s {
        None => "waiting for the simulator…".to_string(),
        Some(s) => {
            let mut line = format!("t = {:6.1} s   score {} : {}", s.t, s.score[0], s.score[1]);
            for (i, r) in s.robots.iter().enumerate() {
                line.push_str(&format!(
                    "   robot {i}: {} {} ({} falls)",
                    WirePosture::name_of(r.posture),
                    WirePolicy::name_of(r.policy),
                    r.falls
                ));
            }
            line
        }
    };
    Paragraph::new(text)
        .style(Style::default())
        .block(Block::bordered())
}

#[cfg(test)]
mod tests {
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use tinker_sim::soccer::match_hook::RobotView;

    use super::*;

    fn snapshot() -> ViewSnapshot {
        let robot = |x, posture| RobotView {
            xy: [x, 0.5],
            yaw: 0.0,
            posture,
            policy: WirePolicy::Bskn as u32,
            falls: 2,
        };
        ViewSnapshot {
            t: 42.0,
            score: [1, 0],
            ball: [0.3, -0.4],
            robots: vec![
                robot(-1.0, WirePosture::Standing as u32),
                robot(1.5, WirePosture::Fallen as u32),
            ],
            field: [6.0, 4.0],
        }
    }

    fn render(s: Option<&ViewSnapshot>) -> String {
        render_with(s, Some(&PlanConfig::default()))
    }

    fn render_with(s: Option<&ViewSnapshot>, plan: Option<&PlanConfig>) -> String {
        let mut t = Terminal::new(TestBackend::new(100, 30)).unwrap();
        t.draw(|f| {
            let [a, b] =
                Layout::vertical([Constraint::Min(8), Constraint::Length(3)]).areas(f.area());
            f.render_widget(field(s, plan), a);
            f.render_widget(status(s), b);
        })
        .unwrap();
        let buf = t.backend().buffer().clone();
        (0..buf.area.height)
            .map(|y| {
                (0..buf.area.width)
                    .map(|x| buf[(x, y)].symbol().to_string())
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn the_view_draws_the_match() {
        let text = render(Some(&snapshot()));
        assert!(text.contains("score 1 : 0"), "{text}");
        assert!(text.contains("robot 0: standing BSKN"), "{text}");
        assert!(text.contains("robot 1: fallen"), "{text}");
        // The robots' labels are printed at their positions, left (robot 0) of right.
        // (On the field's rows only: the title says "1v1".)
        let column = |label: char| {
            text.lines()
                .skip(1)
                .take(26)
                .find_map(|l| l.chars().position(|c| c == label))
                .unwrap_or(usize::MAX)
        };
        assert!(column('0') < column('1'), "{text}");
    }

    #[test]
    fn the_plan_is_drawn_only_when_the_controllers_play_it() {
        // Robot 0 is behind the ball but off its line to the goal: it is sent to the approach
        // point, drawn as a `+`, left of the ball; without the plan nothing is.
        let with = render_with(Some(&snapshot()), Some(&PlanConfig::default()));
        let plus = with
            .lines()
            .find_map(|l| l.chars().position(|c| c == '+'))
            .expect("the planned point is drawn");
        let robot1 = with
            .lines()
            .skip(1)
            .find_map(|l| l.chars().position(|c| c == '1'))
            .unwrap();
        assert!(plus < robot1, "{with}");
        let without = render_with(Some(&snapshot()), None);
        assert!(!without.contains('+'), "{without}");
    }

    #[test]
    fn without_a_snapshot_it_says_it_is_waiting() {
        assert!(render(None).contains("waiting for the simulator"));
    }

    #[test]
    fn the_feed_keeps_the_newest_snapshot_and_the_last_log_lines() {
        let feed = Arc::new(Mutex::new(Feed::default()));
        let json = serde_json::to_string(&snapshot()).unwrap();
        let mut input = String::new();
        for i in 0..6 {
            input.push_str(&format!("warning {i}\n"));
        }
        input.push_str(&format!("{VIEW_PREFIX}{json}\n{VIEW_PREFIX}not json\n"));
        follow(std::io::Cursor::new(input.into_bytes()), Arc::clone(&feed));
        for _ in 0..200 {
            if feed.lock().unwrap().snapshot.is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(20));
        let f = feed.lock().unwrap();
        assert_eq!(f.snapshot.as_ref(), Some(&snapshot()));
        assert_eq!(f.log.len(), LOG_LINES);
        assert_eq!(f.log.back().map(String::as_str), Some("warning 5"));
    }
}
