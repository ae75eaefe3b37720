#!/bin/sh
# Long mutation fuzz of the ULog, DataFlash and CSV readers (toolbox/logs/tests/fuzz.rs), on
# stable Rust, at the lowest priority. Usage, from the repository root:
#   tests/fuzz_readers.sh                 # 100 000 cases per reader
#   FUZZ_SECONDS=3600 tests/fuzz_readers.sh   # one hour per reader
#   FUZZ_ITERATIONS=1000000 FUZZ_SEED=7 tests/fuzz_readers.sh
#   FUZZ_READER=ulog FUZZ_SECONDS=3600 tests/fuzz_readers.sh   # one reader (ulog, dataflash, csv)
# A panic prints the reader, the case seed and where the offending input was saved.
set -eu
cd "$(dirname "$0")/.."
exec nice -n 19 cargo test --release -p idtool-logs --test fuzz -- --ignored --nocapture long_fuzz --test-threads 1
