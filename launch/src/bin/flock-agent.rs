//! `flock-agent`: one sensor process (see the `flock-agent` library, folder `agents/`).

fn main() -> std::process::ExitCode {
    flock_agent::main()
}
