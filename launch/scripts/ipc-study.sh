#!/bin/sh
# The runtimes side by side: flock sim and flock run under each wait strategy, 50 to 500 sensors (docs/results.md).
cd "$(dirname "$0")/../.." && cargo build --release -q -p flock-launch && exec target/release/flock study ipc --sensors 50,120,250,500 "$@"
