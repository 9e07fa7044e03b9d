//! Hosts simulated on this machine for the studies: k − 1 `flock host` processes, each with an
//! iceoryx2 folder of its own (so nothing of iceoryx2 is shared between "hosts"), waiting on a
//! free loopback port, and the hosts file and secret of a run over them. They serve runs one
//! after another until dropped, which stops them and removes what they leave in shared memory.

use anyhow::Context;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// The simulated hosts, and the hosts file naming them.
pub struct SimulatedHosts {
    /// The hosts file (`flock run --hosts`).
    pub file: PathBuf,
    hosts: Vec<(Child, PathBuf)>,
}

impl SimulatedHosts {
    /// Starts `count − 1` hosts besides this one (the world's), with their files in `dir`;
    /// sensors are shared among all `count` hosts by `assign` (a hosts file's rule).
    pub fn start(flock: &Path, count: usize, assign: &str, dir: &Path) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let secret = dir.join("run.secret");
        let password: String = (0..32).map(|_| char::from(b'a' + (rand_byte() % 26))).collect();
        std::fs::write(&secret, format!("flock:{password}\n"))
            .with_context(|| format!("writing {}", secret.display()))?;
        std::fs::set_permissions(&secret, std::fs::Permissions::from_mode(0o600))?;
        let port = std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
        let endpoint = format!("tcp/127.0.0.1:{port}");
        let mut text = format!("listen = \"{endpoint}\"\nsecret = \"run.secret\"\nassign = \"{assign}\"\n");
        let mut hosts = Vec::new();
        let tag = format!("{}-{port}", std::process::id());
        for k in 0..count {
            let name = format!("h{k}");
            text.push_str(&format!("[[host]]\nname = \"{name}\"\n"));
            if k == 0 {
                continue;
            }
            let root = PathBuf::from(format!("/dev/shm/flock-simulated-{tag}-{name}"));
            let log = std::fs::File::create(dir.join(format!("{name}.log")))?;
            let child = Command::new(flock)
                .args(["host", "--connect", &endpoint, "--name", &name, "--secret"])
                .arg(&secret)
                .arg("--out")
                .arg(dir.join(&name))
                .env(flock_ipc::ROOT_VARIABLE, &root)
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(log)
                .spawn()
                .with_context(|| format!("starting flock host {name}"))?;
            hosts.push((child, root));
        }
        let file = dir.join("hosts.toml");
        std::fs::write(&file, text).with_context(|| format!("writing {}", file.display()))?;
        Ok(Self { file, hosts })
    }
}

/// A byte from the kernel's random source (the secret of a study's hosts).
fn rand_byte() -> u8 {
    use std::io::Read;
    let mut b = [0u8; 1];
    let _ = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut b));
    b[0]
}

impl Drop for SimulatedHosts {
    fn drop(&mut self) {
        for (child, root) in &mut self.hosts {
            // SIGTERM: `flock host` stops waiting; it holds nothing between runs.
            let _ = nix::sys::signal::kill(
                nix::unistd::Pid::from_raw(child.id() as i32),
                nix::sys::signal::Signal::SIGTERM,
            );
            let _ = child.wait();
            let _ = std::fs::remove_dir_all(root);
        }
    }
}
