#!/bin/sh
# Section 5.1, Fig. 6: the regular law (20) on the same initial state, one process per sensor; it loses connectivity at the gap.
cd "$(dirname "$0")/../.." && cargo build --release --locked -p flock-launch --bins && exec target/release/flock run scenarios/narrow-gap.toml --set controller=regular "$@"
