//! The training curve: one CSV row per PPO iteration, which network's it is, and how a resumed
//! run carries it on. (Its picture is the caller's: [`super::Progress::saved`].)
//!
//! Why a resumed run rewrites the CSV: the checkpoint is saved every `--save-every` iterations,
//! but a row is written every iteration, so a run stopped between two saves leaves rows the
//! checkpoint does not hold. Resumed, those iterations run again; their old rows would sit in
//! the curve twice (two rows per iteration number, the plot doubling back), so they are dropped —
//! and counted in the message, not silently.

/// Which network's curve a CSV is (the columns after the common ones differ).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CurveKind {
    Frn,
    Bskn,
    Walk,
}

impl CurveKind {
    /// The kind of a curve from its text: the BSKN's has a goal-rate column, the walk's a
    /// speed-error one, the FRN's neither.
    pub fn of(text: &str) -> Self {
        let header = text.lines().next().unwrap_or_default();
        let has = |name: &str| header.split(',').any(|column| column == name);
        if has("goal_rate") {
            CurveKind::Bskn
        } else if has("speed_error_m_s") {
            CurveKind::Walk
        } else {
            CurveKind::Frn
        }
    }
}

/// A curve CSV made fit to carry on from a checkpoint at `iteration`: today's `header` (a curve
/// from an older build keeps its rows, new columns last) and the rows up to that iteration.
/// Returns the text and how many rows past the checkpoint were dropped. Rows whose first field
/// is not an iteration number are kept (they are not this loop's to judge).
pub fn resumed_curve(text: &str, header: &str, iteration: u64) -> (String, usize) {
    let mut kept = String::with_capacity(text.len());
    kept.push_str(header);
    kept.push('\n');
    let mut dropped = 0;
    for row in text.lines().skip(1).filter(|r| !r.is_empty()) {
        let row_iteration = row.split(',').next().and_then(|f| f.parse::<u64>().ok());
        if row_iteration.is_some_and(|i| i > iteration) {
            dropped += 1;
        } else {
            kept.push_str(row);
            kept.push('\n');
        }
    }
    (kept, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "iteration,env_steps,reward";

    #[test]
    fn rows_past_the_checkpoint_are_dropped_and_counted() {
        let text = format!("{HEADER}\n1,10,0.1\n2,20,0.2\n3,30,0.3\n4,40,0.4\n");
        let (kept, dropped) = resumed_curve(&text, HEADER, 2);
        assert_eq!(kept, format!("{HEADER}\n1,10,0.1\n2,20,0.2\n"));
        assert_eq!(dropped, 2);
    }

    #[test]
    fn a_curve_that_ends_at_the_checkpoint_is_unchanged() {
        let text = format!("{HEADER}\n1,10,0.1\n2,20,0.2\n");
        assert_eq!(resumed_curve(&text, HEADER, 2), (text.clone(), 0));
    }

    #[test]
    fn an_older_header_is_replaced_and_its_rows_kept() {
        let text = "iteration,env_steps\n1,10\n2,20\n";
        let (kept, dropped) = resumed_curve(text, HEADER, 5);
        assert_eq!(kept, format!("{HEADER}\n1,10\n2,20\n"));
        assert_eq!(dropped, 0);
    }
}
