//! The rows of `back eval`: one measured figure each, next to the dissertation's figure and the
//! target it is held to, and the table they print as.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Pass,
    Fail,
    /// Measured and shown, not held to a target.
    Reported,
}

impl Status {
    fn label(self) -> &'static str {
        match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Reported => "REPORTED",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub program: &'static str,
    pub metric: String,
    pub measured: String,
    /// The dissertation's figure for the same measurement, or "—".
    pub dissertation: String,
    pub target: String,
    pub status: Status,
}

impl Figure {
    fn new(program: &'static str, metric: &str, measured: String, target: String, ok: Option<bool>) -> Figure {
        let status = match ok {
            None => Status::Reported,
            Some(true) => Status::Pass,
            Some(false) => Status::Fail,
        };
        Figure { program, metric: metric.into(), measured, dissertation: "—".into(), target, status }
    }

    /// `value` (shown with `unit` and `digits` decimals) must be at most `limit`.
    pub fn at_most(program: &'static str, metric: &str, value: f64, limit: f64, unit: &str, digits: usize) -> Figure {
        let shown = |v: f64| format!("{v:.digits$}{unit}");
        Figure::new(program, metric, shown(value), format!("≤ {}", shown(limit)), Some(value <= limit))
    }

    /// `value` must be at least `limit`.
    pub fn at_least(program: &'static str, metric: &str, value: f64, limit: f64, unit: &str, digits: usize) -> Figure {
        let shown = |v: f64| format!("{v:.digits$}{unit}");
        Figure::new(program, metric, shown(value), format!("≥ {}", shown(limit)), Some(value >= limit))
    }

    /// A check that holds or not, with what was seen.
    pub fn check(program: &'static str, metric: &str, seen: String, target: &str, ok: bool) -> Figure {
        Figure::new(program, metric, seen, target.into(), Some(ok))
    }

    /// A figure shown without a target.
    pub fn reported(program: &'static str, metric: &str, seen: String) -> Figure {
        Figure::new(program, metric, seen, "—".into(), None)
    }

    /// The program could not run to its end: one failing row with the reason.
    pub fn broken(program: &'static str, why: &str) -> Figure {
        let first = why.lines().next().unwrap_or(why);
        Figure::new(program, "runs to its end", first.to_string(), "no error".into(), Some(false))
    }

    /// The same row with the dissertation's figure filled in.
    pub fn dissertation(mut self, figure: &str) -> Figure {
        self.dissertation = figure.into();
        self
    }
}

/// The figures as an aligned table, one row each, the header first.
pub fn table(figures: &[Figure]) -> String {
    let head = ["program", "metric", "measured", "dissertation", "target", "status"];
    let rows: Vec<[&str; 6]> = figures
        .iter()
        .map(|f| [f.program, &f.metric, &f.measured, &f.dissertation, &f.target, f.status.label()])
        .collect();
    let mut width = head.map(|h| h.chars().count());
    for r in &rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[&str; 6]| {
        let padded: Vec<String> =
            cells.iter().zip(width).map(|(c, w)| format!("{c}{}", " ".repeat(w - c.chars().count()))).collect();
        format!("{}\n", padded.join(" | ").trim_end())
    };
    let mut out = line(&head);
    out.push_str(&line(&width.map(|w| "-".repeat(w)).each_ref().map(String::as_str)));
    for r in &rows {
        out.push_str(&line(r));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_decide_the_status_and_the_table_lines_up() {
        let a = Figure::at_most("raster", "RMS error", 0.4, 1.0, " mm", 2).dissertation("2 mm");
        let b = Figure::at_least("drone", "waypoints", 3.0, 4.0, "", 0);
        let c = Figure::reported("pr2", "time", "12 s".into());
        assert_eq!((a.status, b.status, c.status), (Status::Pass, Status::Fail, Status::Reported));
        assert_eq!((a.measured.as_str(), a.target.as_str()), ("0.40 mm", "≤ 1.00 mm"));
        let t = table(&[a, b, c]);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 5);
        assert!(lines[0].starts_with("program | metric    | measured"), "{t}");
        assert!(lines[2].ends_with("| 2 mm         | ≤ 1.00 mm | PASS"), "{t}");
        assert!(lines[3].ends_with("FAIL") && lines[4].ends_with("REPORTED"), "{t}");
        assert_eq!(Figure::broken("x", "boom\nmore").measured, "boom");
    }
}
