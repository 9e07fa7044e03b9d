#!/bin/sh
# Section 5.1, Figs. 6-8: 50 sensor processes and a world process pass the narrow gap with the adaptive law.
cd "$(dirname "$0")/../.." || exit 1
echo "narrow-gap.sh: building flock, flock-world, flock-agent and flock-gateway (about 11 minutes on 2 cores the first time, seconds afterwards)" >&2
cargo build --release --locked -p flock-launch --bins && exec target/release/flock run scenarios/narrow-gap.toml "$@"
