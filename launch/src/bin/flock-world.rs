//! `flock-world`: the world process (see the `flock-world` library, folder `world/`).

fn main() -> std::process::ExitCode {
    flock_world::main()
}
