//! The hosts file of a run over several hosts (`flock run SCENARIO --hosts HOSTS.toml`): which
//! hosts take part, where the world's host listens, the run's secret, and which sensors each
//! host runs. [`HostsFile::plan`] turns it into the [`Plan`] every gateway of the run follows.

use crate::plan::{HostName, Plan};
use flock_core::Vec2;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostsFile {
    /// The zenoh endpoint the world's host listens on, e.g. `tcp/192.168.1.10:7447`; every
    /// other host connects to it (`flock host --connect`).
    pub listen: String,
    /// The file that holds the run's credentials, `user:password` on one line, readable by its
    /// owner only; relative to the hosts file. Every host needs a copy.
    pub secret: PathBuf,
    /// How long the run waits for every host to be connected, in seconds.
    #[serde(default = "default_connect_timeout_s")]
    pub connect_timeout_s: f64,
    /// How sensors are shared among the hosts that do not list their own.
    #[serde(default)]
    pub assign: Assign,
    /// The hosts; the first is the world's (where `flock run` runs).
    #[serde(rename = "host")]
    pub hosts: Vec<HostEntry>,
}

fn default_connect_timeout_s() -> f64 {
    20.0
}

/// One host.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostEntry {
    /// Its name: 1–16 characters of `a-z`, `0-9` and `-`, unique in the file.
    pub name: String,
    /// The ids of the sensors it runs; if one host lists them, every host must, and together
    /// they name each sensor once.
    pub sensors: Option<Vec<u32>>,
}

/// How sensors are shared among hosts that list none.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Assign {
    /// Sensor i runs on host i mod H.
    #[default]
    RoundRobin,
    /// Stripes along x of the initial positions: the H-th with the smallest x on the first
    /// host, and so on (neighbours mostly share a host, so fewer messages cross).
    ByPosition,
}

/// Why a hosts file cannot be used: names the file, the field and the value.
#[derive(Debug, thiserror::Error)]
pub enum HostsError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// It is no valid hosts file.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The TOML reader's message.
        message: String,
    },
    /// A field breaks a rule.
    #[error("{path}: {field} = {value}: {why}")]
    Field {
        /// The file.
        path: PathBuf,
        /// The field.
        field: String,
        /// Its value as written.
        value: String,
        /// The rule.
        why: String,
    },
}

impl HostsFile {
    /// Reads and parses `path` (the rules are checked by [`HostsFile::plan`]).
    pub fn read(path: &Path) -> Result<Self, HostsError> {
        let text = std::fs::read_to_string(path).map_err(|source| HostsError::Read { path: path.into(), source })?;
        toml::from_str(&text).map_err(|e| HostsError::Parse { path: path.into(), message: e.message().to_string() })
    }

    /// The secret file, resolved against the hosts file's folder.
    pub fn secret_path(&self, hosts_file: &Path) -> PathBuf {
        match hosts_file.parent() {
            Some(dir) if self.secret.is_relative() => dir.join(&self.secret),
            _ => self.secret.clone(),
        }
    }

    /// The plan of run `run` for sensors starting at `initial` (positions, by id), or the first
    /// broken rule.
    pub fn plan(&self, path: &Path, run: &str, initial: &[Vec2]) -> Result<Plan, HostsError> {
        let field = |field: &str, value: String, why: String| HostsError::Field {
            path: path.into(),
            field: field.into(),
            value,
            why,
        };
        let n = initial.len();
        if self.hosts.len() < 2 {
            let why = "name at least two hosts: the world's first, then the ones it connects".to_string();
            return Err(field("host", format!("{} hosts", self.hosts.len()), why));
        }
        if self.hosts.len() > n + 1 {
            let why = format!("more hosts than the {n} sensors can fill (each host but the world's runs one)");
            return Err(field("host", format!("{} hosts", self.hosts.len()), why));
        }
        crate::session::check_endpoint(&self.listen).map_err(|why| field("listen", quoted(&self.listen), why))?;
        if !(self.connect_timeout_s.is_finite() && self.connect_timeout_s > 0.0 && self.connect_timeout_s <= 3600.0) {
            let why = "must be more than 0 and at most 3600 seconds".to_string();
            return Err(field("connect_timeout_s", self.connect_timeout_s.to_string(), why));
        }
        let mut names: Vec<HostName> = Vec::with_capacity(self.hosts.len());
        for (k, host) in self.hosts.iter().enumerate() {
            let name =
                HostName::new(&host.name).map_err(|why| field(&format!("host[{k}].name"), quoted(&host.name), why))?;
            if names.contains(&name) {
                let why = "another host has this name".to_string();
                return Err(field(&format!("host[{k}].name"), quoted(&host.name), why));
            }
            names.push(name);
        }
        let listed = self.hosts.iter().filter(|h| h.sensors.is_some()).count();
        let assignment = match listed {
            0 => match self.assign {
                Assign::RoundRobin => (0..n).map(|i| (i % self.hosts.len()) as u16).collect(),
                Assign::ByPosition => by_position(initial, self.hosts.len()),
            },
            k if k == self.hosts.len() => self.listed(path, n)?,
            _ => {
                let lacking = self.hosts.iter().position(|h| h.sensors.is_none()).unwrap_or(0);
                let why = "lists no sensors while other hosts do: list them for every host, or for none".to_string();
                return Err(field(&format!("host[{lacking}].sensors"), "(missing)".into(), why));
            }
        };
        for (k, host) in self.hosts.iter().enumerate().skip(1) {
            if !assignment.iter().any(|&h| h as usize == k) {
                let why = "runs no sensor: each host but the world's runs at least one".to_string();
                return Err(field(&format!("host[{k}]"), quoted(&host.name), why));
            }
        }
        Ok(Plan {
            run: run.to_string(),
            hosts: names,
            assignment,
            endpoint: self.listen.clone(),
            connect_timeout_s: self.connect_timeout_s,
        })
    }

    /// The assignment the hosts list, each sensor once.
    fn listed(&self, path: &Path, n: usize) -> Result<Vec<u16>, HostsError> {
        let mut assignment: Vec<Option<u16>> = vec![None; n];
        for (k, host) in self.hosts.iter().enumerate() {
            for &id in host.sensors.as_deref().unwrap_or_default() {
                let field = format!("host[{k}].sensors");
                let broken = |why: String| HostsError::Field {
                    path: path.into(),
                    field: field.clone(),
                    value: id.to_string(),
                    why,
                };
                let slot = assignment.get_mut(id as usize).ok_or_else(|| {
                    broken(format!("no such sensor: the scenario has {n} (0 to {})", n.saturating_sub(1)))
                })?;
                if let Some(other) = slot {
                    return Err(broken(format!(
                        "sensor {id} is already listed by host {}",
                        self.hosts[*other as usize].name
                    )));
                }
                *slot = Some(k as u16);
            }
        }
        match assignment.iter().position(Option::is_none) {
            Some(id) => Err(HostsError::Field {
                path: path.into(),
                field: "host[].sensors".into(),
                value: format!("{} sensors listed", assignment.iter().flatten().count()),
                why: format!("sensor {id} is listed by no host; every one of the {n} must be"),
            }),
            None => Ok(assignment.into_iter().flatten().collect()),
        }
    }
}

fn quoted(text: &str) -> String {
    format!("{text:?}")
}

/// Stripes along x: sensors sorted by initial x (then id) and cut into `hosts` runs of as equal
/// length as can be, the first to host 0.
fn by_position(initial: &[Vec2], hosts: usize) -> Vec<u16> {
    let n = initial.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| initial[a].x.total_cmp(&initial[b].x).then(a.cmp(&b)));
    let mut assignment = vec![0u16; n];
    for (rank, &id) in order.iter().enumerate() {
        assignment[id] = (rank * hosts / n.max(1)) as u16;
    }
    assignment
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn file(text: &str) -> HostsFile {
        toml::from_str(text).expect("parses")
    }

    const TWO: &str =
        "listen = \"tcp/127.0.0.1:7447\"\nsecret = \"s\"\n[[host]]\nname = \"a\"\n[[host]]\nname = \"b\"\n";

    #[test]
    fn round_robin_is_the_default() {
        let plan = file(TWO).plan(Path::new("h.toml"), "r1", &[Vec2::zeros(); 5]).expect("valid");
        assert_eq!(plan.assignment, vec![0, 1, 0, 1, 0]);
        assert_eq!(plan.hosts[1].as_str(), "b");
    }

    #[test]
    fn broken_rules_name_file_field_and_value() {
        let cases = [
            (TWO.replace("\"b\"", "\"a\""), "h.toml: host[1].name = \"a\": another host has this name"),
            (TWO.replace("\"b\"", "\"B!\""), "h.toml: host[1].name = \"B!\""),
            (TWO.replace("tcp/127.0.0.1:7447", "udp/x"), "h.toml: listen = \"udp/x\""),
            (format!("{TWO}sensors = [0, 9]\n"), "h.toml: host[0].sensors = (missing)"),
        ];
        for (text, start) in cases {
            let e = file(&text).plan(Path::new("h.toml"), "r1", &[Vec2::zeros(); 4]).expect_err(&text).to_string();
            assert!(e.starts_with(start), "{e}");
        }
        let listed = TWO
            .replace("name = \"a\"", "name = \"a\"\nsensors = [0, 1]")
            .replace("name = \"b\"", "name = \"b\"\nsensors = [1, 2]");
        let e = file(&listed).plan(Path::new("h.toml"), "r1", &[Vec2::zeros(); 3]).expect_err("twice").to_string();
        assert_eq!(e, "h.toml: host[1].sensors = 1: sensor 1 is already listed by host a");
    }

    /// The example of docs/multi-host.md is a valid hosts file.
    #[test]
    fn the_documented_example_plans_three_hosts() {
        let path = flock_testkit::workspace().join("docs/multi-host/hosts.toml");
        let file = HostsFile::read(&path).expect("reads");
        let initial: Vec<Vec2> = (0..120).map(|i| Vec2::new(f64::from(i), 0.0)).collect();
        let plan = file.plan(&path, "r1", &initial).expect("valid");
        assert_eq!(plan.hosts.iter().map(HostName::as_str).collect::<Vec<_>>(), ["a", "b", "c"]);
        assert_eq!((plan.sensors_of(0).count(), plan.sensors_of(1).count(), plan.sensors_of(2).count()), (40, 40, 40));
        assert!(file.secret_path(&path).ends_with("docs/multi-host/run.secret"));
    }

    proptest! {
        /// Every rule gives every sensor exactly one host, and every host but the world's some.
        #[test]
        fn every_sensor_gets_one_host(xs in proptest::collection::vec(-100.0f64..100.0, 2..60), hosts in 2usize..5, by_x: bool) {
            prop_assume!(hosts <= xs.len());
            let initial: Vec<Vec2> = xs.iter().map(|&x| Vec2::new(x, 0.0)).collect();
            let assignment = if by_x { by_position(&initial, hosts) } else { (0..xs.len()).map(|i| (i % hosts) as u16).collect() };
            prop_assert_eq!(assignment.len(), xs.len());
            for h in 0..hosts {
                prop_assert!(assignment.iter().any(|&a| a as usize == h), "host {} runs none", h);
            }
            if by_x {
                // Stripes: a host further right never holds a sensor left of one of an earlier host.
                for a in 0..xs.len() {
                    for b in 0..xs.len() {
                        if assignment[a] < assignment[b] { prop_assert!(xs[a] <= xs[b]); }
                    }
                }
            }
        }
    }
}
