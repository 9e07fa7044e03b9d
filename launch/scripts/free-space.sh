#!/bin/sh
# 120 sensor processes follow a sine target in free space (the speed reference of docs/results.md).
cd "$(dirname "$0")/../.." && cargo build --release --locked -p flock-launch --bins && exec target/release/flock run scenarios/free-space.toml "$@"
