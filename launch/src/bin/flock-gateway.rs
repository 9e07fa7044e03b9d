//! `flock-gateway`: the host gateway of a run over several hosts (see the `flock-gateway`
//! library, folder `crates/gateway/`).

fn main() -> std::process::ExitCode {
    flock_gateway::main()
}
