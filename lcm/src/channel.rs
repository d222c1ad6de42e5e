//! Channel names and channel patterns as liblcm understands them: every
//! subscription string is a GLib regex implicitly anchored as `^...$`.

use crate::error::{Error, Result};

/// liblcm's `LCM_MAX_CHANNEL_NAME_LENGTH`.
pub const MAX_CHANNEL_LEN: usize = 63;

/// Checks a channel name before it reaches C: 1..=63 ASCII bytes, no NUL.
pub fn validate_channel(channel: &str) -> Result<()> {
    let reason = if channel.is_empty() {
        "empty"
    } else if channel.len() > MAX_CHANNEL_LEN {
        "longer than 63 bytes (liblcm's limit)"
    } else if !channel.is_ascii() {
        "not ASCII (Java's lcm tools mangle non-ASCII names)"
    } else if channel.bytes().any(|b| b == 0) {
        "contains a NUL byte"
    } else {
        return Ok(());
    };
    Err(Error::InvalidChannel {
        channel: channel.to_owned(),
        reason,
    })
}

/// Escapes a channel name so liblcm's regex matches exactly that name
/// (like `g_regex_escape_string`): `A.B` would otherwise match `AxB`.
pub fn exact_pattern(channel: &str) -> String {
    let mut out = String::with_capacity(channel.len() + 4);
    for c in channel.chars() {
        if "\\^$.|?*+()[]{}".contains(c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// Checks a regex pattern for what C can carry (no NUL, not empty).
pub fn validate_pattern(pattern: &str) -> Result<()> {
    if pattern.is_empty() || pattern.bytes().any(|b| b == 0) {
        return Err(Error::Subscribe {
            pattern: pattern.to_owned(),
            reason: "pattern is empty or contains a NUL byte".into(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel_limits() {
        assert!(validate_channel("EST_ROBOT_STATE").is_ok());
        assert!(validate_channel(&"A".repeat(63)).is_ok());
        assert!(validate_channel(&"A".repeat(64)).is_err());
        assert!(validate_channel("").is_err());
        assert!(validate_channel("A\0B").is_err());
        assert!(validate_channel("ZUSTAND_\u{e4}").is_err());
    }

    #[test]
    fn exact_pattern_escapes_metacharacters() {
        assert_eq!(exact_pattern("ATLAS_STATE"), "ATLAS_STATE");
        assert_eq!(exact_pattern("a.b*c"), "a\\.b\\*c");
        assert_eq!(exact_pattern("x(1)"), "x\\(1\\)");
    }
}
