//! The ROS environment variables that ros2-client ignores (stack pitfall 2), read and applied
//! to the DDS participant ourselves.

use std::net::Ipv4Addr;

/// `ROS_AUTOMATIC_DISCOVERY_RANGE` (REP-2022 semantics, as rmw implements them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Discovery on every interface: RustDDS's own default.
    Subnet,
    /// Only this machine: the participant binds to and multicasts on 127.0.0.1 only.
    Localhost,
    /// No automatic discovery. RustDDS cannot turn discovery off; we keep it on loopback,
    /// the nearest it can do, and the node says so at start.
    Off,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RosEnv {
    pub domain_id: u16,
    pub range: DiscoveryRange,
}

impl RosEnv {
    /// Reads the process environment.
    pub fn from_env() -> Result<Self, String> {
        Self::from_vars(|k| std::env::var(k).ok())
    }

    /// Reads the variables through `get`, so tests need not touch the process environment.
    pub fn from_vars(get: impl Fn(&str) -> Option<String>) -> Result<Self, String> {
        let domain_id = match get("ROS_DOMAIN_ID").map(|s| s.trim().to_string()) {
            None => 0,
            Some(s) if s.is_empty() => 0,
            Some(s) => match s.parse::<u16>() {
                // 232 is the largest id whose RTPS ports fit in 16 bits (rmw's own limit).
                Ok(d) if d <= 232 => d,
                _ => {
                    return Err(format!(
                        "ROS_DOMAIN_ID='{s}': must be a whole number 0..232"
                    ))
                }
            },
        };
        let range = match get("ROS_AUTOMATIC_DISCOVERY_RANGE").map(|s| s.trim().to_uppercase()) {
            Some(s) if s == "LOCALHOST" => DiscoveryRange::Localhost,
            Some(s) if s == "OFF" => DiscoveryRange::Off,
            Some(s) if s == "SUBNET" => DiscoveryRange::Subnet,
            // Unset or SYSTEM_DEFAULT: Jazzy still honours the deprecated ROS_LOCALHOST_ONLY.
            Some(s) if s.is_empty() || s == "SYSTEM_DEFAULT" => legacy_localhost(&get)?,
            None => legacy_localhost(&get)?,
            Some(s) => {
                return Err(format!(
                    "ROS_AUTOMATIC_DISCOVERY_RANGE='{s}': must be SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT"
                ))
            }
        };
        Ok(Self { domain_id, range })
    }

    /// The interfaces the participant may use; `None` = all.
    pub fn networks(&self) -> Option<Vec<Ipv4Addr>> {
        match self.range {
            DiscoveryRange::Subnet => None,
            DiscoveryRange::Localhost | DiscoveryRange::Off => Some(vec![Ipv4Addr::LOCALHOST]),
        }
    }
}

fn legacy_localhost(get: &impl Fn(&str) -> Option<String>) -> Result<DiscoveryRange, String> {
    match get("ROS_LOCALHOST_ONLY")
        .map(|s| s.trim().to_string())
        .as_deref()
    {
        Some("1") => Ok(DiscoveryRange::Localhost),
        None | Some("") | Some("0") => Ok(DiscoveryRange::Subnet),
        Some(s) => Err(format!("ROS_LOCALHOST_ONLY='{s}': must be 0 or 1")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> Result<RosEnv, String> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        RosEnv::from_vars(|k| m.get(k).cloned())
    }

    #[test]
    fn defaults_are_domain_0_on_the_subnet() {
        assert_eq!(
            env(&[]).unwrap(),
            RosEnv {
                domain_id: 0,
                range: DiscoveryRange::Subnet
            }
        );
        assert_eq!(env(&[]).unwrap().networks(), None);
    }

    #[test]
    fn localhost_from_either_variable_and_the_new_one_wins() {
        let l = env(&[
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "localhost"),
            ("ROS_DOMAIN_ID", "42"),
        ])
        .unwrap();
        assert_eq!((l.domain_id, l.range), (42, DiscoveryRange::Localhost));
        assert_eq!(l.networks(), Some(vec![Ipv4Addr::LOCALHOST]));
        assert_eq!(
            env(&[("ROS_LOCALHOST_ONLY", "1")]).unwrap().range,
            DiscoveryRange::Localhost
        );
        let both = env(&[
            ("ROS_LOCALHOST_ONLY", "1"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET"),
        ]);
        assert_eq!(both.unwrap().range, DiscoveryRange::Subnet);
        assert_eq!(
            env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")])
                .unwrap()
                .networks(),
            Some(vec![Ipv4Addr::LOCALHOST])
        );
    }

    #[test]
    fn bad_values_are_refused_with_the_variable_named() {
        assert!(env(&[("ROS_DOMAIN_ID", "300")])
            .unwrap_err()
            .contains("ROS_DOMAIN_ID"));
        assert!(env(&[("ROS_DOMAIN_ID", "x")])
            .unwrap_err()
            .contains("ROS_DOMAIN_ID"));
        assert!(env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN")])
            .unwrap_err()
            .contains("SUBNET"));
        assert!(env(&[("ROS_LOCALHOST_ONLY", "yes")])
            .unwrap_err()
            .contains("ROS_LOCALHOST_ONLY"));
    }
}
