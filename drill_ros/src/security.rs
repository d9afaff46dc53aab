//! DDS Security from the sros2 environment conventions, which neither ros2-client nor RustDDS
//! reads: `ROS_SECURITY_ENABLE`, `ROS_SECURITY_STRATEGY`, `ROS_SECURITY_KEYSTORE` and the
//! enclave (`--ros-args --enclave NAME`, `ROS_SECURITY_ENCLAVE_OVERRIDE`, or our own
//! `ROS_SECURITY_ENCLAVE`). The enclave's directory is `KEYSTORE/enclaves/NAME`, laid out as
//! sros2 lays it out (scripts/security/make_keystore.sh writes one).
//!
//! The decision is pure ([`SecurityEnv::decide`]) so it is tested in the default build; only
//! [`participant`] differs between builds with and without the `security` feature.

use super::env::RosEnv;
use ros2_client::dds::rustdds::{DomainParticipant, DomainParticipantBuilder};
use std::path::{Path, PathBuf};

/// The files RustDDS's builtin plugins read from an enclave (sros2's names).
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// Whether this binary can secure its participant at all.
pub const BUILT_WITH_SECURITY: bool = cfg!(feature = "security");

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// Missing security files are an error.
    Enforce,
    /// Missing security files: run unsecured, saying so (rcl's default).
    Permissive,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SecurityEnv {
    pub enable: bool,
    pub strategy: Strategy,
    pub keystore: Option<PathBuf>,
    /// Absolute enclave name, `/` when none is given (as rcl does).
    pub enclave: String,
}

/// What the node does with its participant.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Decision {
    Off,
    /// Secure with the files in `dir`.
    On {
        enclave: String,
        dir: PathBuf,
        strategy: Strategy,
    },
    /// Permissive and a file is missing: unsecured, with the reason to log.
    Unsecured {
        reason: String,
    },
}

impl SecurityEnv {
    pub fn from_env(cli_enclave: Option<&str>) -> Result<Self, String> {
        Self::from_vars(|k| std::env::var(k).ok(), cli_enclave)
    }

    /// Stricter than rcl on purpose: rcl takes any value but `true` for "off", so a typo such as
    /// `ROS_SECURITY_ENABLE=1` would run a node unsecured without a word.
    pub fn from_vars(
        get: impl Fn(&str) -> Option<String>,
        cli_enclave: Option<&str>,
    ) -> Result<Self, String> {
        let val = |k: &str| {
            get(k)
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
        };
        let enable = match val("ROS_SECURITY_ENABLE").as_deref() {
            None | Some("false") => false,
            Some("true") => true,
            Some(s) => return Err(format!("ROS_SECURITY_ENABLE='{s}': must be true or false")),
        };
        let strategy = match val("ROS_SECURITY_STRATEGY").as_deref() {
            None | Some("Permissive") => Strategy::Permissive,
            Some("Enforce") => Strategy::Enforce,
            Some(s) => {
                return Err(format!(
                    "ROS_SECURITY_STRATEGY='{s}': must be Enforce or Permissive"
                ))
            }
        };
        // rcl's order: the override, then --enclave; ROS_SECURITY_ENCLAVE is ours, for shells
        // that start one node per environment.
        let enclave = val("ROS_SECURITY_ENCLAVE_OVERRIDE")
            .or_else(|| cli_enclave.map(str::to_string))
            .or_else(|| val("ROS_SECURITY_ENCLAVE"))
            .unwrap_or_else(|| "/".to_string());
        if !enclave.starts_with('/')
            || enclave
                .split('/')
                .skip(1)
                .any(|t| t == "." || t == ".." || (t.is_empty() && enclave != "/"))
        {
            return Err(format!(
                "enclave '{enclave}': must be an absolute name such as /drill/plant"
            ));
        }
        Ok(Self {
            enable,
            strategy,
            keystore: val("ROS_SECURITY_KEYSTORE").map(PathBuf::from),
            enclave,
        })
    }

    /// The enclave's directory, `KEYSTORE/enclaves/NAME`.
    pub fn enclave_dir(&self) -> Option<PathBuf> {
        self.keystore.as_ref().map(|k| {
            k.join("enclaves")
                .join(self.enclave.trim_start_matches('/'))
        })
    }

    /// On, off or (Permissive only) unsecured for a missing file; an error names what is wrong.
    /// `built_with_security` is [`BUILT_WITH_SECURITY`] outside tests.
    pub fn decide(&self, built_with_security: bool) -> Result<Decision, String> {
        if !self.enable {
            return Ok(Decision::Off);
        }
        if !built_with_security {
            // Never fall back here, whatever the strategy: the user asked for a secured graph.
            return Err(
                "ROS_SECURITY_ENABLE=true, but this binary was built without DDS Security; build \
                 it with `cargo build --release --features security` (README \"Running with DDS \
                 Security\")"
                    .into(),
            );
        }
        let missing = |reason: String| match self.strategy {
            Strategy::Enforce => Err(format!("DDS Security (Enforce): {reason}")),
            Strategy::Permissive => Ok(Decision::Unsecured { reason }),
        };
        let Some(dir) = self.enclave_dir() else {
            return missing("ROS_SECURITY_KEYSTORE is not set".into());
        };
        for f in ENCLAVE_FILES {
            let p = dir.join(f);
            match std::fs::read(&p) {
                Err(e) => {
                    return missing(format!(
                        "{}: {e} (enclave {}; give it with --ros-args --enclave NAME or \
                         ROS_SECURITY_ENCLAVE)",
                        p.display(),
                        self.enclave
                    ))
                }
                // A file that is there but is not what its name says is an error in either
                // strategy: RustDDS's own refusal would not say which file it was.
                Ok(bytes) => {
                    if let Err(what) = plausible(f, &bytes) {
                        return Err(format!("DDS Security: {}: {what}", p.display()));
                    }
                }
            }
        }
        Ok(Decision::On {
            enclave: self.enclave.clone(),
            dir,
            strategy: self.strategy,
        })
    }
}

/// A first look at a security file's form, so that a truncated or swapped file is refused
/// with its name; the signatures and chains are RustDDS's to check.
fn plausible(name: &str, bytes: &[u8]) -> Result<(), &'static str> {
    let text = String::from_utf8_lossy(bytes);
    let ok = match name {
        "key.pem" => text.contains("-----BEGIN") && text.contains("PRIVATE KEY-----"),
        n if n.ends_with(".pem") => {
            text.contains("-----BEGIN CERTIFICATE-----")
                && text.contains("-----END CERTIFICATE-----")
        }
        // openssl smime -sign: a multipart/signed S/MIME message with its signature part.
        _ => text.contains("pkcs7-signature") && text.contains("<dds"),
    };
    if ok {
        Ok(())
    } else if name == "key.pem" {
        Err("not a PEM private key")
    } else if name.ends_with(".pem") {
        Err("not a PEM certificate")
    } else {
        Err("not an S/MIME-signed DDS Security XML document (openssl smime -sign)")
    }
}

/// What a node logs about security once its rosout is up: `warn` when it was asked for and
/// runs without it (Permissive).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SecurityNote {
    pub warn: bool,
    pub text: String,
}

/// The node's DDS participant on the networks `env` allows, secured as `sec` says. Returns it
/// with the line to log about security (None when it is off).
pub fn participant(
    env: &RosEnv,
    sec: &SecurityEnv,
) -> Result<(DomainParticipant, Option<SecurityNote>), String> {
    let decision = sec.decide(BUILT_WITH_SECURITY)?;
    let mut builder = DomainParticipantBuilder::new(env.domain_id);
    if let Some(nets) = env.networks() {
        builder = builder.with_only_networks(nets);
    }
    let (builder, note) = match &decision {
        Decision::Off => (builder, None),
        Decision::Unsecured { reason } => (
            builder,
            Some(SecurityNote {
                warn: true,
                text: format!("DDS Security requested but OFF (Permissive strategy): {reason}"),
            }),
        ),
        Decision::On {
            enclave,
            dir,
            strategy,
        } => (
            secure(builder, dir)?,
            Some(SecurityNote {
                warn: false,
                text: format!(
                    "DDS Security ON: enclave {enclave} ({}), strategy {strategy:?}",
                    dir.display()
                ),
            }),
        ),
    };
    let p = builder.build().map_err(|e| match &decision {
        Decision::On { dir, .. } => format!(
            "DDS Security: the participant on domain {} refused the files in {}: {e:?}",
            env.domain_id,
            dir.display()
        ),
        _ => format!("DDS participant on domain {}: {e:?}", env.domain_id),
    })?;
    Ok((p, note))
}

#[cfg(feature = "security")]
fn secure(b: DomainParticipantBuilder, dir: &Path) -> Result<DomainParticipantBuilder, String> {
    use ros2_client::dds::rustdds::DomainParticipantSecurityConfigFiles;
    // sros2 writes unencrypted keys (RustDDS cannot decrypt a protected one yet).
    Ok(b.builtin_security(
        DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new()),
    ))
}

#[cfg(not(feature = "security"))]
fn secure(_: DomainParticipantBuilder, _: &Path) -> Result<DomainParticipantBuilder, String> {
    // decide() refuses first; kept as an error rather than unreachable!() all the same.
    Err("built without the `security` feature".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn sec(pairs: &[(&str, &str)], cli: Option<&str>) -> Result<SecurityEnv, String> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        SecurityEnv::from_vars(|k| m.get(k).cloned(), cli)
    }

    fn keystore(enclave: &str, files: &[&str]) -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        let e = d
            .path()
            .join("enclaves")
            .join(enclave.trim_start_matches('/'));
        std::fs::create_dir_all(&e).unwrap();
        for f in files {
            let text = match *f {
                "key.pem" => "-----BEGIN PRIVATE KEY-----\n-----END PRIVATE KEY-----\n",
                f if f.ends_with(".pem") => {
                    "-----BEGIN CERTIFICATE-----\n-----END CERTIFICATE-----\n"
                }
                _ => "<dds/>\napplication/x-pkcs7-signature\n",
            };
            std::fs::write(e.join(f), text).unwrap();
        }
        d
    }

    #[test]
    fn off_unless_enabled_and_typos_are_refused() {
        assert_eq!(sec(&[], None).unwrap().decide(false), Ok(Decision::Off));
        let s = sec(&[("ROS_SECURITY_ENABLE", "false")], None).unwrap();
        assert_eq!(s.decide(true), Ok(Decision::Off));
        for (k, v) in [
            ("ROS_SECURITY_ENABLE", "1"),
            ("ROS_SECURITY_STRATEGY", "enforce"),
        ] {
            assert!(sec(&[(k, v)], None).unwrap_err().contains(k));
        }
        assert!(sec(&[], Some("drill/plant"))
            .unwrap_err()
            .contains("absolute"));
        assert!(sec(&[], Some("/drill/../x")).is_err());
    }

    #[test]
    fn a_build_without_the_feature_refuses_whatever_the_strategy() {
        for strategy in ["Enforce", "Permissive"] {
            let s = sec(
                &[
                    ("ROS_SECURITY_ENABLE", "true"),
                    ("ROS_SECURITY_STRATEGY", strategy),
                ],
                None,
            )
            .unwrap();
            assert!(s.decide(false).unwrap_err().contains("--features security"));
        }
    }

    #[test]
    fn enclave_precedence_follows_rcl() {
        let s = sec(
            &[
                ("ROS_SECURITY_ENCLAVE", "/a"),
                ("ROS_SECURITY_KEYSTORE", "/ks"),
            ],
            Some("/b"),
        )
        .unwrap();
        assert_eq!(s.enclave, "/b");
        assert_eq!(s.enclave_dir().unwrap(), PathBuf::from("/ks/enclaves/b"));
        let s = sec(
            &[
                ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/c"),
                ("ROS_SECURITY_ENCLAVE", "/a"),
            ],
            Some("/b"),
        )
        .unwrap();
        assert_eq!(s.enclave, "/c");
        assert_eq!(
            sec(&[("ROS_SECURITY_ENCLAVE", "/a")], None)
                .unwrap()
                .enclave,
            "/a"
        );
        assert_eq!(sec(&[], None).unwrap().enclave, "/");
    }

    #[test]
    fn enforce_names_the_missing_file_permissive_runs_unsecured() {
        let ks = keystore("/drill/plant", &ENCLAVE_FILES[..4]);
        let vars = |strategy: &'static str| {
            vec![
                ("ROS_SECURITY_ENABLE", "true"),
                ("ROS_SECURITY_STRATEGY", strategy),
                ("ROS_SECURITY_KEYSTORE", ks.path().to_str().unwrap()),
            ]
        };
        let e = sec(&vars("Enforce"), Some("/drill/plant"))
            .unwrap()
            .decide(true)
            .unwrap_err();
        assert!(
            e.contains("Enforce") && e.contains("drill/plant/governance.p7s"),
            "{e}"
        );
        match sec(&vars("Permissive"), Some("/drill/plant"))
            .unwrap()
            .decide(true)
        {
            Ok(Decision::Unsecured { reason }) => assert!(reason.contains("governance.p7s")),
            other => panic!("{other:?}"),
        }
        let e = sec(
            &[
                ("ROS_SECURITY_ENABLE", "true"),
                ("ROS_SECURITY_STRATEGY", "Enforce"),
            ],
            None,
        )
        .unwrap()
        .decide(true)
        .unwrap_err();
        assert!(e.contains("ROS_SECURITY_KEYSTORE"), "{e}");
    }

    #[test]
    fn a_file_of_the_wrong_form_is_named_in_either_strategy() {
        let ks = keystore("/drill/plant", &ENCLAVE_FILES);
        let bad = ks.path().join("enclaves/drill/plant/cert.pem");
        std::fs::write(&bad, "-----BEGIN CERTIFICATE-----\ntruncat").unwrap();
        let e = sec(
            &[
                ("ROS_SECURITY_ENABLE", "true"),
                ("ROS_SECURITY_KEYSTORE", ks.path().to_str().unwrap()),
            ],
            Some("/drill/plant"),
        )
        .unwrap()
        .decide(true)
        .unwrap_err();
        assert!(
            e.contains("drill/plant/cert.pem") && e.contains("certificate"),
            "{e}"
        );
    }

    #[test]
    fn all_files_present_is_on_with_the_enclave_dir() {
        let ks = keystore("/drill/plant", &ENCLAVE_FILES);
        let s = sec(
            &[
                ("ROS_SECURITY_ENABLE", "true"),
                ("ROS_SECURITY_KEYSTORE", ks.path().to_str().unwrap()),
            ],
            Some("/drill/plant"),
        )
        .unwrap();
        assert_eq!(
            s.decide(true),
            Ok(Decision::On {
                enclave: "/drill/plant".into(),
                dir: ks.path().join("enclaves/drill/plant"),
                strategy: Strategy::Permissive
            })
        );
    }
}
