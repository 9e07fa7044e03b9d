#!/bin/sh
# The runtimes side by side: flock sim on one thread and on every core, flock run under each
# wait strategy, and the NumPy baseline, 50 to 500 sensors (docs/performance.md).
cd "$(dirname "$0")/../.." && cargo build --release --locked -p flock-launch --bins && exec target/release/flock study speed --n 50,120,250,500 "$@"
