#!/bin/sh
# Section 5.1, Figs. 6-8: 50 sensor processes and a world process pass the narrow gap with the adaptive law.
cd "$(dirname "$0")/../.." && cargo build --release -q -p flock-launch && exec target/release/flock run scenarios/narrow-gap.toml "$@"
