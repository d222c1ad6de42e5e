//! Drawing the run monitor: a ratatui frame for terminals, plain lines for
//! pipes and logs. Both read a [`RunMonitor`] and change nothing.

use std::time::Instant;

use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Cell, Paragraph, Row, Table};
use ratatui::Frame;

use super::monitor::{Health, MonitorRow, RunMonitor};
use super::supervisor::ProcState;

fn health_style(h: &Health) -> Style {
    match h {
        Health::Ok => Style::default().fg(Color::Green),
        Health::Warn(_) | Health::NoStatus | Health::Stale { .. } => {
            Style::default().fg(Color::Yellow)
        }
        Health::Error(_) => Style::default().fg(Color::Red),
        Health::Down => Style::default().fg(Color::DarkGray),
    }
}

fn state_style(s: &ProcState) -> Style {
    match s {
        ProcState::Running { .. } => Style::default().fg(Color::Green),
        ProcState::Backoff { .. } => Style::default().fg(Color::Yellow),
        ProcState::Exited { gave_up: false, .. } | ProcState::Stopped => {
            Style::default().fg(Color::DarkGray)
        }
        _ => Style::default().fg(Color::Red),
    }
}

fn fmt_rate(r: Option<f64>) -> String {
    r.map(|r| format!("{r:.1}")).unwrap_or_else(|| "-".into())
}

fn fmt_uptime(r: &MonitorRow) -> String {
    r.uptime
        .map(|u| format!("{:.0}s", u.as_secs_f64()))
        .unwrap_or_else(|| "-".into())
}

/// Draw the monitor: process table, progress, recent events, key help.
pub fn draw(frame: &mut Frame, m: &RunMonitor, now: Instant) {
    let table = m.table(now);
    let [top, mid, bottom, help] = Layout::vertical([
        Constraint::Length(table.len() as u16 + 3),
        Constraint::Length(m.progress.len().max(1) as u16 + 2),
        Constraint::Min(3),
        Constraint::Length(1),
    ])
    .areas(frame.area());

    let header = Row::new(
        [
            "process", "state", "pid", "health", "rate Hz", "restarts", "up", "log",
        ]
        .map(|h| Cell::from(h).style(Style::default().add_modifier(Modifier::BOLD))),
    );
    let rows = table.iter().map(|r| {
        Row::new(vec![
            Cell::from(r.row.name.clone()),
            Cell::from(r.row.state.label()).style(state_style(&r.row.state)),
            Cell::from(
                r.row
                    .pid()
                    .map(|p| p.to_string())
                    .unwrap_or_else(|| "-".into()),
            ),
            Cell::from(r.health.label()).style(health_style(&r.health)),
            Cell::from(fmt_rate(r.rate_hz)),
            Cell::from(format!("{} [{}]", r.row.restarts, r.row.restart_policy)),
            Cell::from(fmt_uptime(r)),
            Cell::from(r.row.log_path.display().to_string()),
        ])
    });
    let elapsed = now.saturating_duration_since(m.started).as_secs_f64();
    let t = Table::new(
        rows,
        [
            Constraint::Length(12),
            Constraint::Length(12),
            Constraint::Length(8),
            Constraint::Length(24),
            Constraint::Length(8),
            Constraint::Length(18),
            Constraint::Length(6),
            Constraint::Min(10),
        ],
    )
    .header(header)
    .block(
        Block::default()
            .borders(Borders::ALL)
            .title(format!(" {} - {elapsed:.0} s ", m.title)),
    );
    frame.render_widget(t, top);

    let progress: Vec<Line> = if m.progress.is_empty() {
        vec![Line::from("(no walking task)")]
    } else {
        m.progress.iter().map(|l| Line::from(l.as_str())).collect()
    };
    frame.render_widget(
        Paragraph::new(progress).block(Block::default().borders(Borders::ALL).title(" walk ")),
        mid,
    );

    let shown = bottom.height.saturating_sub(2) as usize;
    let events: Vec<Line> = m
        .events
        .iter()
        .skip(m.events.len().saturating_sub(shown))
        .map(|(t, e)| Line::from(format!("{:7.1}s  {e}", t.as_secs_f64())))
        .collect();
    frame.render_widget(
        Paragraph::new(events).block(Block::default().borders(Borders::ALL).title(" events ")),
        bottom,
    );
    frame.render_widget(
        Paragraph::new("q / Ctrl-C: stop the session").style(Style::default().fg(Color::DarkGray)),
        help,
    );
}

/// The table as plain lines, for a non-terminal stdout.
pub fn plain_table(m: &RunMonitor, now: Instant) -> Vec<String> {
    let elapsed = now.saturating_duration_since(m.started).as_secs_f64();
    let mut out = Vec::new();
    for r in m.table(now) {
        out.push(format!(
            "[{elapsed:7.1}s] {:<12} {:<12} pid {:<7} health {:<16} rate {:>8} restarts {}",
            r.row.name,
            r.row.state.label(),
            r.row
                .pid()
                .map(|p| p.to_string())
                .unwrap_or_else(|| "-".into()),
            r.health.label(),
            fmt_rate(r.rate_hz),
            r.row.restarts,
        ));
    }
    for p in &m.progress {
        out.push(format!("[{elapsed:7.1}s] walk: {p}"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::session::{Heartbeat, ProcessRow};
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;
    use std::path::PathBuf;

    #[test]
    fn draws_rows_health_and_events() {
        let t0 = Instant::now();
        let mut m = RunMonitor::new("session", t0);
        m.set_rows(&[ProcessRow {
            name: "sim".into(),
            command: "sim".into(),
            restart_policy: "never".into(),
            state: ProcState::Running {
                pid: 4242,
                since: t0,
            },
            restarts: 2,
            last_exit: None,
            log_path: PathBuf::from("runs/x/sim.log"),
        }]);
        m.heartbeat(
            Heartbeat {
                name: "sim".into(),
                pid: 4242,
                health: 0,
                message: String::new(),
                rate_hz: 999.5,
                ticks: 1,
                decode_errors: 0,
            },
            t0,
        );
        m.event(t0, "sim started (pid 4242)");
        let mut term = Terminal::new(TestBackend::new(120, 20)).unwrap();
        term.draw(|f| draw(f, &m, t0)).unwrap();
        let text: String = term
            .backend()
            .buffer()
            .content()
            .iter()
            .map(|c| c.symbol())
            .collect();
        for want in ["sim", "4242", "ok", "999.5", "2 [never]", "sim started"] {
            assert!(text.contains(want), "{want:?} missing from the frame");
        }
        let lines = plain_table(&m, t0);
        assert!(lines[0].contains("running") && lines[0].contains("999.5"));
    }
}
