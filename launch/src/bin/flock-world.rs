//! `flock-world`: the world process (see the `flock-world-process` library, folder `world/`).

fn main() -> std::process::ExitCode {
    flock_world_process::main()
}
