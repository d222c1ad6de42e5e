//! Reading and writing scenario files (TOML), with errors that name the
//! field and the line.

use std::path::Path;

use thiserror::Error;

use crate::model::{Channel, Scenario};

/// Why a scenario could not be read or is not valid.
#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The TOML is malformed, a field is unknown or has the wrong type.
    #[error("{}line {line}, column {column}: {message}", origin.as_deref().map(|o| format!("{o}: ")).unwrap_or_default())]
    Parse {
        origin: Option<String>,
        line: usize,
        column: usize,
        message: String,
    },
    /// The file parses but a value makes no sense.
    #[error("{}{}field `{field}`: {message}", origin.as_deref().map(|o| format!("{o}: ")).unwrap_or_default(), line.map(|l| format!("line {l}, ")).unwrap_or_default())]
    Invalid {
        origin: Option<String>,
        field: String,
        line: Option<usize>,
        message: String,
    },
    #[error("unknown scenario `{name}`; embedded ones are: {available}")]
    UnknownName { name: String, available: String },
    #[error("cannot write scenario as TOML: {0}")]
    Serialize(String),
}

impl ScenarioError {
    /// The line the error points at, if known (1-based).
    pub fn line(&self) -> Option<usize> {
        match self {
            ScenarioError::Parse { line, .. } => Some(*line),
            ScenarioError::Invalid { line, .. } => *line,
            _ => None,
        }
    }

    fn with_origin(mut self, o: &str) -> Self {
        match &mut self {
            ScenarioError::Parse { origin, .. } | ScenarioError::Invalid { origin, .. } => {
                *origin = Some(o.to_string())
            }
            _ => {}
        }
        self
    }
}

/// 1-based line and column of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(offset, |i| offset - i - 1) + 1;
    (line, column)
}

/// Parses and validates a scenario from TOML text.
pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
    let scenario: Scenario = toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map_or((0, 0), |s| line_column(text, s.start));
        ScenarioError::Parse {
            origin: None,
            line,
            column,
            message: e.message().trim().to_string(),
        }
    })?;
    validate(&scenario).map_err(|(field, message)| ScenarioError::Invalid {
        origin: None,
        line: locate(text, &field),
        field,
        message,
    })?;
    Ok(scenario)
}

/// Reads a scenario file.
pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
        path: path.display().to_string(),
        source,
    })?;
    from_toml_str(&text).map_err(|e| e.with_origin(&path.display().to_string()))
}

/// Writes a scenario as TOML (the embedded ones can be dumped and edited).
pub fn to_toml_string(scenario: &Scenario) -> Result<String, ScenarioError> {
    toml::to_string_pretty(scenario).map_err(|e| ScenarioError::Serialize(e.to_string()))
}

/// Validates a scenario; on error gives the field path and the reason.
pub fn validate(s: &Scenario) -> Result<(), (String, String)> {
    let finite = |field: &str, v: &[f64]| -> Result<(), (String, String)> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err((field.to_string(), format!("must be finite, got {v:?}")))
        }
    };
    let positive = |field: &str, v: &[f64]| -> Result<(), (String, String)> {
        if v.iter().all(|x| x.is_finite() && *x > 0.0) {
            Ok(())
        } else {
            Err((
                field.to_string(),
                format!("must be positive and finite, got {v:?}"),
            ))
        }
    };
    if s.name.trim().is_empty() {
        return Err(("name".into(), "must not be empty".into()));
    }
    positive("time_limit", &[s.time_limit])?;
    finite("robot.mid_feet", &s.robot.mid_feet)?;
    if !(0.05..=1.0).contains(&s.robot.stance_width) {
        return Err((
            "robot.stance_width".into(),
            format!("must be within 0.05..1.0 m, got {}", s.robot.stance_width),
        ));
    }
    if !(0.3..=1.5).contains(&s.robot.pelvis_height) {
        return Err((
            "robot.pelvis_height".into(),
            format!("must be within 0.3..1.5 m, got {}", s.robot.pelvis_height),
        ));
    }
    if let Some(z) = s.robot.sole_z {
        finite("robot.sole_z", &[z])?;
    }
    for (name, q) in &s.robot.joints {
        finite(&format!("robot.joints.{name}"), &[*q])?;
    }
    if let Some(g) = &s.goal {
        finite("goal", &[g.x, g.y, g.yaw])?;
    }
    let channels: [(&str, &Channel); 8] = [
        ("joint_position", &s.sensors.joint_position),
        ("joint_velocity", &s.sensors.joint_velocity),
        ("joint_effort", &s.sensors.joint_effort),
        ("imu_orientation", &s.sensors.imu_orientation),
        ("imu_angular_velocity", &s.sensors.imu_angular_velocity),
        (
            "imu_linear_acceleration",
            &s.sensors.imu_linear_acceleration,
        ),
        ("foot_force", &s.sensors.foot_force),
        ("foot_torque", &s.sensors.foot_torque),
    ];
    for (name, c) in channels {
        if !(c.std.is_finite() && c.std >= 0.0) {
            return Err((
                format!("sensors.{name}.std"),
                format!("must be >= 0, got {}", c.std),
            ));
        }
        finite(&format!("sensors.{name}.bias"), &[c.bias])?;
        if !(c.delay.is_finite() && (0.0..=1.0).contains(&c.delay)) {
            return Err((
                format!("sensors.{name}.delay"),
                format!("must be within 0..1 s, got {}", c.delay),
            ));
        }
    }
    for (i, p) in s.pushes.iter().enumerate() {
        if !(p.time.is_finite() && p.time >= 0.0) {
            return Err((
                format!("push[{i}].time"),
                format!("must be >= 0, got {}", p.time),
            ));
        }
        positive(&format!("push[{i}].duration"), &[p.duration])?;
        finite(&format!("push[{i}].force"), &p.force)?;
        finite(&format!("push[{i}].point"), &p.point)?;
        if p.body.trim().is_empty() {
            return Err((format!("push[{i}].body"), "must name a link".into()));
        }
    }
    let mut names = std::collections::BTreeSet::new();
    for (i, o) in s.terrain.iter().enumerate() {
        if o.name.trim().is_empty() {
            return Err((format!("terrain[{i}].name"), "must not be empty".into()));
        }
        if !names.insert(o.name.as_str()) {
            return Err((
                format!("terrain[{i}].name"),
                format!("`{}` is used twice", o.name),
            ));
        }
        finite(&format!("terrain[{i}].center"), &o.center)?;
        finite(&format!("terrain[{i}].rpy"), &o.rpy)?;
        positive(&format!("terrain[{i}].size"), &o.size)?;
    }
    for (i, e) in s.map_errors.iter().enumerate() {
        for n in &e.objects {
            if !names.contains(n.as_str()) {
                return Err((
                    format!("map_error[{i}].objects"),
                    format!("no terrain object named `{n}`"),
                ));
            }
        }
        finite(&format!("map_error[{i}].offset"), &e.offset)?;
        finite(&format!("map_error[{i}].rpy"), &e.rpy)?;
    }
    Ok(())
}

/// Finds the line of a field path such as `terrain[3].size` or
/// `robot.stance_width` in TOML text: the n-th `[[terrain]]` header, then
/// the key under it. Falls back to the table header's line.
fn locate(text: &str, field: &str) -> Option<usize> {
    let mut parts: Vec<(String, Option<usize>)> = field
        .split('.')
        .map(|p| match p.find('[') {
            Some(b) => (p[..b].to_string(), p[b + 1..p.len() - 1].parse().ok()),
            None => (p.to_string(), None),
        })
        .collect();
    let lines: Vec<&str> = text.lines().collect();
    let key_line = |from: usize, key: &str| -> Option<usize> {
        for (j, l) in lines.iter().enumerate().skip(from) {
            let t = l.trim_start();
            if j > from && t.starts_with('[') {
                return None;
            }
            if let Some(rest) = t.strip_prefix(key) {
                if rest.trim_start().starts_with('=') {
                    return Some(j + 1);
                }
            }
        }
        None
    };
    let key = parts.pop()?.0;
    if parts.is_empty() {
        // A top-level key, before any header.
        return key_line(0, &key);
    }
    // The table header for the remaining parts.
    let header_name = parts
        .iter()
        .map(|(n, _)| n.as_str())
        .collect::<Vec<_>>()
        .join(".");
    let index = parts.last().and_then(|(_, i)| *i);
    let header = match index {
        Some(n) => lines
            .iter()
            .enumerate()
            .filter(|(_, l)| l.trim() == format!("[[{header_name}]]"))
            .nth(n)
            .map(|(j, _)| j),
        None => lines
            .iter()
            .position(|l| l.trim() == format!("[{header_name}]")),
    };
    match header {
        Some(h) => key_line(h, &key).or(Some(h + 1)),
        None => {
            // Maybe an inline table: `robot = { ... }` or a dotted key.
            let first = &parts[0].0;
            key_line(0, first)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
    }

    #[test]
    fn locate_finds_array_table_keys() {
        let t = "name = \"x\"\n[[terrain]]\nname = \"a\"\nsize = [1,1,1]\n[[terrain]]\nname = \"b\"\nsize = [0,1,1]\n";
        assert_eq!(locate(t, "terrain[1].size"), Some(7));
        assert_eq!(locate(t, "terrain[0].name"), Some(3));
        assert_eq!(locate(t, "name"), Some(1));
    }
}
