//! Which LCM URL to use, checking it before liblcm does, and explaining a
//! failed `lcm_create` (liblcm only prints `perror` text to stderr).

use std::net::{Ipv4Addr, UdpSocket};

use crate::error::{Error, Result};

/// The project's default: liblcm's default group and port, explicitly ttl=0
/// so traffic never leaves the machine.
pub const DEFAULT_URL: &str = "udpm://239.255.76.67:7667?ttl=0";

/// Environment variable liblcm (and every LCM tool) reads for the default URL.
pub const URL_ENV: &str = "LCM_DEFAULT_URL";

/// `url`, else `$LCM_DEFAULT_URL` when set and non-empty, else [`DEFAULT_URL`].
pub fn resolve_url(url: Option<&str>) -> String {
    if let Some(u) = url.filter(|u| !u.is_empty()) {
        return u.to_owned();
    }
    match std::env::var(URL_ENV) {
        Ok(u) if !u.is_empty() => u,
        _ => DEFAULT_URL.to_owned(),
    }
}

/// Receive buffer requested for `udpm://` URLs that name none: fragmented
/// messages arrive as a burst of 64 kB datagrams, and the kernel default
/// (~208 kB) overflows with a few hundred kB in flight. Capped at
/// `net.core.rmem_max` so the kernel grants it in full (liblcm warns
/// otherwise); raise that sysctl for larger messages.
pub const DEFAULT_RECV_BUF_SIZE: u32 = 8 << 20;

/// `url` with `recv_buf_size` added for `udpm://` when it has none.
pub fn with_default_recv_buf(url: &str) -> String {
    let Ok(parsed) = parse_url(url) else {
        return url.to_owned();
    };
    if parsed.provider != "udpm" || parsed.options.iter().any(|(k, _)| k == "recv_buf_size") {
        return url.to_owned();
    }
    let rmem_max = std::fs::read_to_string("/proc/sys/net/core/rmem_max")
        .ok()
        .and_then(|s| s.trim().parse::<u32>().ok());
    let size = rmem_max.map_or(DEFAULT_RECV_BUF_SIZE, |m| m.min(DEFAULT_RECV_BUF_SIZE));
    let sep = if url.contains('?') { '&' } else { '?' };
    format!("{url}{sep}recv_buf_size={size}")
}

/// The parts of a URL `provider://network?k=v&...`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParsedUrl {
    pub provider: String,
    pub network: String,
    pub options: Vec<(String, String)>,
}

/// A UDP multicast endpoint from a `udpm://` URL.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UdpmTarget {
    pub group: Ipv4Addr,
    pub port: u16,
    pub ttl: u8,
}

const PROVIDERS: [&str; 5] = ["udpm", "file", "memq", "tcpq", "mpudpm"];
const LIBLCM_DEFAULT_GROUP: Ipv4Addr = Ipv4Addr::new(239, 255, 76, 67);
const LIBLCM_DEFAULT_PORT: u16 = 7667;

/// Splits a URL; rejects unknown providers.
pub fn parse_url(url: &str) -> Result<ParsedUrl> {
    let invalid = |reason: String| Error::InvalidUrl {
        url: url.to_owned(),
        reason,
    };
    let (provider, rest) = url.split_once("://").ok_or_else(|| {
        invalid("expected provider://network, e.g. udpm://239.255.76.67:7667?ttl=0".into())
    })?;
    if !PROVIDERS.contains(&provider) {
        return Err(invalid(format!(
            "unknown provider {provider:?} (liblcm has {})",
            PROVIDERS.join(", ")
        )));
    }
    let (network, query) = rest.split_once('?').unwrap_or((rest, ""));
    let mut options = Vec::new();
    for kv in query.split('&').filter(|s| !s.is_empty()) {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| invalid(format!("option {kv:?} is not key=value")))?;
        options.push((k.to_owned(), v.to_owned()));
    }
    Ok(ParsedUrl {
        provider: provider.to_owned(),
        network: network.to_owned(),
        options,
    })
}

/// Checks a `udpm://` URL the way liblcm would parse it, with reasons.
pub fn parse_udpm(url: &str) -> Result<Option<UdpmTarget>> {
    let parsed = parse_url(url)?;
    if parsed.provider != "udpm" {
        return Ok(None);
    }
    let invalid = |reason: String| Error::InvalidUrl {
        url: url.to_owned(),
        reason,
    };
    let (addr, port) = parsed
        .network
        .split_once(':')
        .unwrap_or((&parsed.network, ""));
    let group = if addr.is_empty() {
        LIBLCM_DEFAULT_GROUP
    } else {
        addr.parse::<Ipv4Addr>()
            .map_err(|_| invalid(format!("{addr:?} is not an IPv4 address")))?
    };
    if !group.is_multicast() {
        return Err(invalid(format!(
            "{group} is not a multicast address (224.0.0.0/4); LCM's default group is {LIBLCM_DEFAULT_GROUP}"
        )));
    }
    let port = if port.is_empty() {
        LIBLCM_DEFAULT_PORT
    } else {
        port.parse::<u16>()
            .ok()
            .filter(|p| *p > 0)
            .ok_or_else(|| invalid(format!("port {port:?} is not in 1..=65535")))?
    };
    let mut ttl = 0u8;
    for (k, v) in &parsed.options {
        match k.as_str() {
            "ttl" => {
                ttl = v
                    .parse::<u8>()
                    .map_err(|_| invalid(format!("ttl={v} is not in 0..=255")))?
            }
            "recv_buf_size" => {
                v.parse::<u32>()
                    .map_err(|_| invalid(format!("recv_buf_size={v} is not a byte count")))?;
            }
            other => {
                return Err(invalid(format!(
                    "unknown udpm option {other:?} (ttl, recv_buf_size)"
                )))
            }
        }
    }
    Ok(Some(UdpmTarget { group, port, ttl }))
}

/// Why liblcm could not open `url`, and what to do about it. Best effort: it
/// re-runs liblcm's own checks (a route to the group, the interface's
/// MULTICAST flag) to name the cause.
pub fn diagnose_create_failure(url: &str, stage: &str) -> Error {
    let (reason, hint) = match parse_udpm(url) {
        Err(e) => return e,
        Ok(Some(target)) => diagnose_udpm(target, stage),
        Ok(None) => (
            format!("liblcm rejected the URL at {stage}"),
            "check the provider's options (file:// needs an existing, readable log in read mode)"
                .to_owned(),
        ),
    };
    Error::Create {
        url: url.to_owned(),
        reason,
        hint,
    }
}

const ROUTE_HINT: &str =
    "add a multicast route over loopback: `ip route add 239.255.0.0/16 dev lo` \
(or 224.0.0.0/4), and give lo the MULTICAST flag: `ip link set lo multicast on`";

fn diagnose_udpm(target: UdpmTarget, stage: &str) -> (String, String) {
    // liblcm connect()s a test socket to the group; no route makes that fail.
    let connect = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0))
        .and_then(|s| s.connect((target.group, target.port)));
    if let Err(e) = connect {
        let lo_down = interface_flags("lo").is_some_and(|f| f & IFF_UP == 0);
        let hint = if lo_down {
            format!("bring loopback up: `ip link set lo up`; then {ROUTE_HINT}")
        } else {
            ROUTE_HINT.to_owned()
        };
        return (
            format!("no route to multicast group {} ({e})", target.group),
            hint,
        );
    }
    let route = route_interface(target.group);
    if let Some(iface) = &route {
        if interface_has_multicast(iface) == Some(false) {
            return (
                format!(
                    "the route to {} uses interface {iface}, which lacks the MULTICAST flag ({stage})",
                    target.group
                ),
                format!("`ip link set {iface} multicast on`"),
            );
        }
    }
    let via = route.map(|i| format!(" via {i}")).unwrap_or_default();
    (
        format!(
            "{stage} failed: liblcm's multicast self-test did not receive its own packet on {}:{}{via}",
            target.group, target.port
        ),
        format!("{ROUTE_HINT}; also check that no firewall drops UDP to port {}", target.port),
    )
}

/// The interface of the most specific IPv4 route covering `addr`, from
/// `/proc/net/route` (Linux).
fn route_interface(addr: Ipv4Addr) -> Option<String> {
    let table = std::fs::read_to_string("/proc/net/route").ok()?;
    let a = u32::from(addr);
    let mut best: Option<(u32, String)> = None;
    for line in table.lines().skip(1) {
        let cols: Vec<&str> = line.split_whitespace().collect();
        if cols.len() < 8 {
            continue;
        }
        // Destination and mask are little-endian hex of the network-order address.
        let dest = u32::from_str_radix(cols[1], 16).ok()?.swap_bytes();
        let mask = u32::from_str_radix(cols[7], 16).ok()?.swap_bytes();
        if a & mask == dest
            && best
                .as_ref()
                .is_none_or(|(m, _)| mask.count_ones() > m.count_ones())
        {
            best = Some((mask, cols[0].to_owned()));
        }
    }
    best.map(|(_, iface)| iface)
}

const IFF_UP: u32 = 0x1;
const IFF_MULTICAST: u32 = 0x1000;

/// Interface flags via `SIOCGIFFLAGS` (sysfs would show the flags of the
/// network namespace that mounted it, not ours).
fn interface_flags(iface: &str) -> Option<u32> {
    let sock = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).ok()?;
    // SAFETY: ifreq is plain data; zeroed is a valid value.
    let mut req: libc::ifreq = unsafe { std::mem::zeroed() };
    let name = iface.as_bytes();
    if name.len() >= req.ifr_name.len() {
        return None;
    }
    for (d, s) in req.ifr_name.iter_mut().zip(name) {
        *d = *s as libc::c_char;
    }
    use std::os::fd::AsRawFd;
    // SAFETY: a valid socket and a NUL-terminated ifreq for SIOCGIFFLAGS.
    let rc = unsafe { libc::ioctl(sock.as_raw_fd(), libc::SIOCGIFFLAGS, &mut req) };
    if rc != 0 {
        return None;
    }
    // SAFETY: SIOCGIFFLAGS filled the flags member of the union.
    Some(unsafe { req.ifr_ifru.ifru_flags } as u16 as u32)
}

fn interface_has_multicast(iface: &str) -> Option<bool> {
    interface_flags(iface).map(|f| f & IFF_MULTICAST != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recv_buf_is_added_only_where_missing() {
        let u = with_default_recv_buf("udpm://239.255.76.67:7667?ttl=0");
        assert!(
            u.starts_with("udpm://239.255.76.67:7667?ttl=0&recv_buf_size="),
            "{u}"
        );
        assert!(parse_udpm(&u).is_ok());
        assert!(with_default_recv_buf("udpm://").starts_with("udpm://?recv_buf_size="));
        let given = "udpm://239.255.76.67:7667?recv_buf_size=4096";
        assert_eq!(with_default_recv_buf(given), given);
        assert_eq!(with_default_recv_buf("memq://"), "memq://");
    }

    #[test]
    fn explicit_url_wins() {
        assert_eq!(resolve_url(Some("memq://")), "memq://");
    }

    #[test]
    fn udpm_parsing_matches_liblcm_defaults() {
        let t = parse_udpm("udpm://239.255.76.67:7667?ttl=0")
            .unwrap()
            .unwrap();
        assert_eq!(
            t,
            UdpmTarget {
                group: LIBLCM_DEFAULT_GROUP,
                port: 7667,
                ttl: 0
            }
        );
        let t = parse_udpm("udpm://").unwrap().unwrap();
        assert_eq!(
            (t.group, t.port),
            (LIBLCM_DEFAULT_GROUP, LIBLCM_DEFAULT_PORT)
        );
        let t = parse_udpm("udpm://:17200?ttl=1&recv_buf_size=2097152")
            .unwrap()
            .unwrap();
        assert_eq!((t.port, t.ttl), (17200, 1));
        assert_eq!(parse_udpm("memq://").unwrap(), None);
    }

    #[test]
    fn bad_urls_say_why() {
        let msg = |u: &str| parse_udpm(u).unwrap_err().to_string();
        assert!(msg("udpm://10.1.2.3:7667").contains("not a multicast address"));
        assert!(msg("udpm://239.255.76.67:70000").contains("port"));
        assert!(msg("udpm://239.255.76.67:7667?ttl=300").contains("ttl"));
        assert!(msg("udpm://239.255.76.67:7667?tll=0").contains("unknown udpm option"));
        assert!(msg("udp://239.255.76.67:7667").contains("unknown provider"));
        assert!(msg("239.255.76.67:7667").contains("provider://"));
    }

    #[test]
    fn route_lookup_finds_the_multicast_route() {
        // This machine's set-up (see notes): 239.255.0.0/16 dev lo.
        let iface = route_interface(Ipv4Addr::new(239, 255, 76, 67));
        assert!(
            iface.is_some(),
            "no IPv4 route covers 239.255.76.67: {ROUTE_HINT}"
        );
    }
}
