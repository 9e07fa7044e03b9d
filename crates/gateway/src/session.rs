//! The zenoh side of a run over several hosts: the configuration of each session (explicit
//! endpoints, no scouting, the run's credentials), the run's key expressions, and the secret.
//!
//! The world's host's gateway is a zenoh router listening on the hosts file's endpoint; every
//! other host opens a client session to it and to nothing else. Multicast and gossip scouting
//! are off, no session listens on anything but that one endpoint, and the router accepts only
//! sessions that prove the run's user and password (zenoh's `usrpwd` authentication). So a run
//! reaches out to nothing on its own, and a session without the run's secret is refused.

use std::path::{Path, PathBuf};
use zenoh::Wait;

/// The run's credentials, read from its secret file.
#[derive(Clone)]
pub struct Secret {
    /// The file (zenoh's router reads it as its dictionary of users).
    pub path: PathBuf,
    /// The user.
    pub user: String,
    password: String,
}

impl std::fmt::Debug for Secret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Secret {{ path: {:?}, user: {:?}, password: (hidden) }}", self.path, self.user)
    }
}

/// Why a secret file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SecretError {
    /// It could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Others than its owner may read it.
    #[error("{path}: mode {mode:o} lets others read the run's password; make it the owner's alone (chmod 600)")]
    Open {
        /// The file.
        path: PathBuf,
        /// Its permission bits.
        mode: u32,
    },
    /// Its content is no `user:password` line.
    #[error("{path}: {why}")]
    Form {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
}

impl Secret {
    /// Reads `path`: one line `user:password` (letters, digits and `-_.+/=`, the password at
    /// least 16 characters), readable by its owner only.
    pub fn read(path: &Path) -> Result<Self, SecretError> {
        use std::os::unix::fs::MetadataExt;
        let read = |source| SecretError::Read { path: path.into(), source };
        let meta = std::fs::metadata(path).map_err(read)?;
        if meta.mode() & 0o077 != 0 {
            return Err(SecretError::Open { path: path.into(), mode: meta.mode() & 0o7777 });
        }
        let text = std::fs::read_to_string(path).map_err(read)?;
        let form = |why: &str| SecretError::Form { path: path.into(), why: why.to_string() };
        let line = text.trim_end_matches('\n');
        if line.contains('\n') {
            return Err(form("holds more than one line; write one line `user:password`"));
        }
        let (user, password) = line.split_once(':').ok_or_else(|| form("no `:`; write one line `user:password`"))?;
        let allowed = |s: &str| s.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.+/=".contains(&b));
        if user.is_empty() || !allowed(user) || !allowed(password) {
            return Err(form("user and password take letters, digits and -_.+/= only, and the user at least one"));
        }
        if password.len() < 16 {
            return Err(form("the password is shorter than 16 characters"));
        }
        Ok(Self { path: path.into(), user: user.into(), password: password.into() })
    }
}

/// Checks that `endpoint` is a zenoh TCP endpoint with an address and a port.
pub fn check_endpoint(endpoint: &str) -> Result<(), String> {
    let Some(address) = endpoint.strip_prefix("tcp/") else {
        return Err("a run's endpoint is `tcp/<address>:<port>`, e.g. tcp/192.168.1.10:7447".into());
    };
    match address.rsplit_once(':') {
        Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok_and(|p| p > 0) => Ok(()),
        _ => Err("a run's endpoint is `tcp/<address>:<port>`, e.g. tcp/192.168.1.10:7447".into()),
    }
}

/// Settings every session of a run shares: no scouting of any kind, no timestamps, no admin
/// space, and a lease of `lease_ms` (how long a silent peer is kept).
fn common() -> Result<zenoh::Config, zenoh::Error> {
    let mut config = zenoh::Config::default();
    for (key, value) in [
        ("scouting/multicast/enabled", "false"),
        ("scouting/gossip/enabled", "false"),
        ("timestamping/enabled", "false"),
        ("adminspace/enabled", "false"),
        ("transport/link/tx/lease", "3000"),
        ("transport/unicast/lowlatency", "false"),
        ("transport/link/tx/queue/batching/enabled", "true"),
    ] {
        config.insert_json5(key, value)?;
    }
    Ok(config)
}

/// The world's host: a router that listens on `endpoint` only and admits the sessions that
/// prove `secret`.
pub fn router_config(endpoint: &str, secret: &Secret) -> Result<zenoh::Config, zenoh::Error> {
    let mut config = common()?;
    config.insert_json5("mode", "\"router\"")?;
    config.insert_json5("listen/endpoints", &json_list(&[endpoint]))?;
    config.insert_json5("connect/endpoints", "[]")?;
    config.insert_json5("transport/auth/usrpwd/dictionary_file", &json_string(&secret.path.display().to_string()))?;
    prove(&mut config, secret)?;
    Ok(config)
}

/// Any other host (and `flock host`): a client of the router at `endpoint` and of nothing
/// else, listening on nothing, proving `secret`.
pub fn client_config(endpoint: &str, secret: &Secret) -> Result<zenoh::Config, zenoh::Error> {
    let mut config = common()?;
    config.insert_json5("mode", "\"client\"")?;
    config.insert_json5("connect/endpoints", &json_list(&[endpoint]))?;
    config.insert_json5("listen/endpoints", "[]")?;
    prove(&mut config, secret)?;
    Ok(config)
}

/// The user and password a session proves (zenoh's `usrpwd`).
fn prove(config: &mut zenoh::Config, secret: &Secret) -> Result<(), zenoh::Error> {
    config.insert_json5("transport/auth/usrpwd/user", &json_string(&secret.user))?;
    config.insert_json5("transport/auth/usrpwd/password", &json_string(&secret.password))
}

fn json_string(text: &str) -> String {
    serde_json::to_string(text).unwrap_or_default()
}

fn json_list(items: &[&str]) -> String {
    serde_json::to_string(items).unwrap_or_default()
}

/// Opens a session with `config`.
pub fn open(config: zenoh::Config) -> Result<zenoh::Session, zenoh::Error> {
    zenoh::open(config).wait()
}

/// The key expressions of run `run`, all under `flock/<run>/`, and those of the hosts waiting
/// for a run, under `flock/hosts/`.
#[derive(Debug, Clone)]
pub struct Keys {
    run: String,
}

impl Keys {
    /// The keys of run `run`.
    pub fn new(run: &str) -> Self {
        Self { run: run.to_string() }
    }

    /// Where the frames for host `name` go.
    pub fn to_host(&self, name: &str) -> String {
        format!("flock/{}/to/{name}", self.run)
    }

    /// The liveliness token of host `name`'s gateway in the run.
    pub fn gateway(&self, name: &str) -> String {
        format!("flock/{}/gateway/{name}", self.run)
    }

    /// Every gateway's liveliness token of the run.
    pub fn gateways(&self) -> String {
        format!("flock/{}/gateway/*", self.run)
    }
}

/// The liveliness token of `flock host --name NAME` while it waits for a run, and the key it
/// is offered runs on.
pub fn waiting_host(name: &str) -> String {
    format!("flock/hosts/{name}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A secret file in `dir` with `line`, readable by its owner only.
    fn secret_file(dir: &flock_testkit::TempDir, name: &str, line: &str) -> Secret {
        use std::os::unix::fs::PermissionsExt;
        let path = dir.path(name);
        std::fs::write(&path, line).expect("write");
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).expect("chmod");
        Secret::read(&path).expect("valid")
    }

    /// A port of loopback nobody listens on (the race with another process is harmless here).
    fn free_port() -> u16 {
        std::net::TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).expect("a port")
    }

    /// A session without the run's user and password is refused by the world's host's router;
    /// with them it is admitted.
    #[test]
    fn the_router_refuses_a_session_without_the_run_secret() {
        let dir = flock_testkit::TempDir::new("secret");
        let run = secret_file(&dir, "run", "flock:the-runs-own-password-0123\n");
        let wrong = secret_file(&dir, "wrong", "flock:not-the-runs-password-4567\n");
        let stranger = secret_file(&dir, "stranger", "mallory:the-runs-own-password-0123\n");
        let endpoint = format!("tcp/127.0.0.1:{}", free_port());
        let router = open(router_config(&endpoint, &run).expect("config")).expect("the router listens");
        for refused in [&wrong, &stranger] {
            let attempt = open(client_config(&endpoint, refused).expect("config"));
            assert!(attempt.is_err(), "{} was admitted", refused.path.display());
        }
        let admitted = open(client_config(&endpoint, &run).expect("config")).expect("the run's secret is admitted");
        let _ = admitted.close().wait();
        let _ = router.close().wait();
    }

    #[test]
    fn endpoints_are_tcp_with_a_port() {
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        assert!(check_endpoint("tcp/[::1]:7447").is_ok());
        for bad in ["udp/1.2.3.4:7", "tcp/1.2.3.4", "tcp/:7447", "tcp/h:0", "7447"] {
            assert!(check_endpoint(bad).is_err(), "{bad}");
        }
    }

    /// What the acceptance asks to show: no scouting, only the given endpoints.
    #[test]
    fn sessions_scout_nothing_and_use_only_their_endpoint() {
        let dir = flock_testkit::TempDir::new("secret");
        let path = dir.path("s");
        std::fs::write(&path, "flock:0123456789abcdefXYZ\n").expect("write");
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).expect("chmod");
        let secret = Secret::read(&path).expect("valid");
        let router = router_config("tcp/127.0.0.1:7447", &secret).expect("config");
        let client = client_config("tcp/127.0.0.1:7447", &secret).expect("config");
        for config in [&router, &client] {
            assert_eq!(config.get_json("scouting/multicast/enabled").expect("key"), "false");
            assert_eq!(config.get_json("scouting/gossip/enabled").expect("key"), "false");
        }
        assert_eq!(router.get_json("listen/endpoints").expect("key"), "[\"tcp/127.0.0.1:7447\"]");
        assert_eq!(router.get_json("connect/endpoints").expect("key"), "[]");
        assert_eq!(client.get_json("connect/endpoints").expect("key"), "[\"tcp/127.0.0.1:7447\"]");
        assert_eq!(client.get_json("listen/endpoints").expect("key"), "[]");
        assert!(!format!("{secret:?}").contains("0123456789"), "the password is not printed");
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).expect("chmod");
        assert!(matches!(Secret::read(&path), Err(SecretError::Open { .. })));
    }
}
