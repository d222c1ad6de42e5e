//! Drawing the spy: the channel table, and the decoded fields of the
//! selected channel. Reads a [`SpyState`], changes nothing.

use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Cell, Paragraph, Row, Table, TableState};
use ratatui::Frame;

use super::state::{flatten_fields, SpyState};

fn human_bps(b: f64) -> String {
    if b >= 1e6 {
        format!("{:.2} MB/s", b / 1e6)
    } else if b >= 1e3 {
        format!("{:.1} kB/s", b / 1e3)
    } else {
        format!("{b:.0} B/s")
    }
}

/// Draw the spy at time `now_us` (same clock as the message timestamps).
pub fn draw(frame: &mut Frame, s: &SpyState, now_us: i64, url: &str) {
    let area = frame.area();
    let (table_area, detail_area, help_area) = if s.watching {
        let [a, b, c] = Layout::vertical([
            Constraint::Length((s.len() as u16 + 3).min(area.height / 2)),
            Constraint::Min(3),
            Constraint::Length(1),
        ])
        .areas(area);
        (a, Some(b), c)
    } else {
        let [a, c] = Layout::vertical([Constraint::Min(3), Constraint::Length(1)]).areas(area);
        (a, None, c)
    };

    let header = Row::new(
        [
            "channel",
            "type",
            "count",
            "rate Hz",
            "bandwidth",
            "jitter ms",
            "undecodable",
            "unknown",
        ]
        .map(|h| Cell::from(h).style(Style::default().add_modifier(Modifier::BOLD))),
    );
    let rows: Vec<Row> = s
        .channels()
        .map(|c| {
            let (rate, bw, jitter) = c.live(now_us);
            let ty = c.type_name.clone().unwrap_or_else(|| match c.fingerprint {
                Some(fp) => format!("? {fp:016x}"),
                None => "?".into(),
            });
            let bad = c.undecodable > 0 || c.unknown_type > 0;
            Row::new(vec![
                Cell::from(c.name.clone()),
                Cell::from(ty),
                Cell::from(c.count.to_string()),
                Cell::from(format!("{rate:.1}")),
                Cell::from(human_bps(bw)),
                Cell::from(
                    jitter
                        .map(|j| format!("{:.2}", j * 1e3))
                        .unwrap_or_else(|| "-".into()),
                ),
                Cell::from(c.undecodable.to_string()),
                Cell::from(c.unknown_type.to_string()),
            ])
            .style(if bad {
                Style::default().fg(Color::Yellow)
            } else {
                Style::default()
            })
        })
        .collect();
    let table = Table::new(
        rows,
        [
            Constraint::Min(20),
            Constraint::Min(28),
            Constraint::Length(9),
            Constraint::Length(9),
            Constraint::Length(11),
            Constraint::Length(9),
            Constraint::Length(11),
            Constraint::Length(8),
        ],
    )
    .header(header)
    .row_highlight_style(Style::default().add_modifier(Modifier::REVERSED))
    .block(
        Block::default()
            .borders(Borders::ALL)
            .title(format!(" foothold spy - {url} - {} channels ", s.len())),
    );
    let mut ts = TableState::default().with_selected(Some(s.selected));
    frame.render_stateful_widget(table, table_area, &mut ts);

    if let (Some(area), Some(c)) = (detail_area, s.selected_channel()) {
        let lines: Vec<Line> = match s.selected_decoded() {
            Some(Ok(v)) => flatten_fields(&v, 8)
                .into_iter()
                .map(|(k, v)| Line::from(format!("{k:<40} {v}")))
                .collect(),
            Some(Err(e)) => vec![Line::from(format!("cannot decode: {e}"))],
            None => vec![],
        };
        let title = format!(
            " {} : {} ",
            c.name,
            c.type_name.as_deref().unwrap_or("unknown type")
        );
        frame.render_widget(
            Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(title)),
            area,
        );
    }
    frame.render_widget(
        Paragraph::new("up/down: select   enter: fields   q: quit")
            .style(Style::default().fg(Color::DarkGray)),
        help_area,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmgen::{Schema, TypeDb};
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    #[test]
    fn draws_table_and_selected_fields() {
        let db = TypeDb::new(
            Schema::from_sources(&[(
                "p.lcm",
                "package probe; struct point_t { double x; double y; }",
            )])
            .unwrap(),
        );
        let fp = db.fingerprint("probe.point_t").unwrap();
        let mut msg = fp.to_be_bytes().to_vec();
        msg.extend_from_slice(&0.25f64.to_be_bytes());
        msg.extend_from_slice(&7.0f64.to_be_bytes());
        let mut s = SpyState::new(db);
        for k in 0..20 {
            s.on_message("POINTS", k * 50_000, &msg);
        }
        s.toggle_watch();
        let mut term = Terminal::new(TestBackend::new(130, 24)).unwrap();
        term.draw(|f| draw(f, &s, 1_000_000, "udpm://x")).unwrap();
        let text: String = term
            .backend()
            .buffer()
            .content()
            .iter()
            .map(|c| c.symbol())
            .collect();
        for want in ["POINTS", "probe.point_t", "20.0", "0.250000", "7.000000"] {
            assert!(text.contains(want), "{want:?} missing");
        }
    }
}
