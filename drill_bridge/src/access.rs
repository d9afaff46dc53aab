//! Who may command the graph through the station. On 127.0.0.1 the machine's own users may, with
//! no token; a server bound to any other address needs a token, which every command must carry.
//! Browsers add a second rule: a page from another origin may not command (the Origin header
//! must name this server), so a web page a user happens to open cannot drive the rig.

use std::fmt;

/// The addresses on which the station is open to the machine's own users without a token.
const OPEN_ADDRESSES: &[&str] = &["127.0.0.1", "localhost", "::1"];

/// Why a request was turned away, with the HTTP status it gets.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Denied {
    pub status: u16,
    pub reason: String,
}

impl fmt::Display for Denied {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", self.reason, self.status)
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Access {
    token: Option<String>,
}

impl Access {
    /// The policy for servers bound to `addresses`: `token` (empty = none) is required wherever
    /// it is set, and must be set when any address is not one of [`OPEN_ADDRESSES`].
    pub fn new(token: &str, addresses: &[&str]) -> Result<Self, String> {
        let token = (!token.is_empty()).then(|| token.to_string());
        if token.is_none() {
            if let Some(a) = addresses.iter().find(|a| !OPEN_ADDRESSES.contains(a)) {
                return Err(format!(
                    "binding {a} needs a token: set access.token (or DRILL_BRIDGE_TOKEN); \
                     only {} are served without one",
                    OPEN_ADDRESSES.join(", ")
                ));
            }
        }
        Ok(Self { token })
    }

    pub fn token_required(&self) -> bool {
        self.token.is_some()
    }

    /// Whether a request may command: `token` is what it carried (header or query), `origin`
    /// its Origin header (browsers send one), `host` its Host header.
    pub fn check(
        &self,
        token: Option<&str>,
        origin: Option<&str>,
        host: Option<&str>,
    ) -> Result<(), Denied> {
        if let Some(origin) = origin {
            let same = host.is_some_and(|h| {
                origin
                    .strip_prefix("http://")
                    .or_else(|| origin.strip_prefix("https://"))
                    == Some(h)
            });
            if !same {
                return Err(Denied {
                    status: 403,
                    reason: format!(
                        "refused: Origin {origin} is not this station's ({})",
                        host.unwrap_or("no Host header")
                    ),
                });
            }
        }
        match (&self.token, token) {
            (None, _) => Ok(()),
            (Some(_), None) | (Some(_), Some("")) => Err(Denied {
                status: 401,
                reason: "refused: this station needs a token with every command".into(),
            }),
            (Some(want), Some(got)) if same_secret(want, got) => Ok(()),
            (Some(_), Some(_)) => Err(Denied {
                status: 403,
                reason: "refused: wrong token".into(),
            }),
        }
    }
}

/// Compares without stopping at the first differing byte, so the time taken does not tell an
/// attacker how much of a guess was right.
fn same_secret(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    let mut diff = (a.len() != b.len()) as u8;
    for i in 0..a.len().max(b.len()) {
        diff |= a.get(i).copied().unwrap_or(0) ^ b.get(i).copied().unwrap_or(0);
    }
    diff == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_needs_no_token_and_any_other_address_does() {
        let open = Access::new("", &["127.0.0.1", "127.0.0.1"]).unwrap();
        assert!(!open.token_required());
        assert_eq!(open.check(None, None, Some("127.0.0.1:8080")), Ok(()));
        let e = Access::new("", &["127.0.0.1", "127.0.0.2"]).unwrap_err();
        assert!(e.contains("127.0.0.2") && e.contains("access.token"), "{e}");
        assert!(Access::new("s3cret", &["127.0.0.2"])
            .unwrap()
            .token_required());
    }

    #[test]
    fn a_set_token_is_required_and_compared_whole() {
        let a = Access::new("s3cret", &["127.0.0.2"]).unwrap();
        let host = Some("127.0.0.2:8080");
        assert_eq!(a.check(None, None, host).unwrap_err().status, 401);
        assert_eq!(a.check(Some(""), None, host).unwrap_err().status, 401);
        for wrong in ["s3cre", "s3crett", "S3cret", "x"] {
            assert_eq!(
                a.check(Some(wrong), None, host).unwrap_err().status,
                403,
                "{wrong}"
            );
        }
        assert_eq!(a.check(Some("s3cret"), None, host), Ok(()));
    }

    #[test]
    fn a_page_of_another_origin_may_not_command_even_with_no_token_set() {
        let a = Access::new("", &["127.0.0.1"]).unwrap();
        let host = Some("127.0.0.1:8080");
        assert_eq!(a.check(None, Some("http://127.0.0.1:8080"), host), Ok(()));
        for origin in ["http://evil.example", "http://127.0.0.1:9999", "null"] {
            let e = a.check(None, Some(origin), host).unwrap_err();
            assert_eq!(e.status, 403, "{origin}");
            assert!(e.reason.contains(origin), "{e}");
        }
        assert!(a.check(None, Some("http://127.0.0.1:8080"), None).is_err());
    }
}
