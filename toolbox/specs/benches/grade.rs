//! Grading the whole inner-loop set (specs/sets/evtol-inner.toml: 30 bindings, 38 points, 3 axes) on the
//! three-axis hover diagram (8-state eVTOL plant, PID attitude loops, second-order rate-limited
//! actuators; 21 states in all): the number an optimiser pays per design evaluation. The goal is
//! under 5 ms on one core; measured 3.45 ms of CPU per grading (8.25 ms before the batch solve:
//! every grid response of the set now comes from one closed-loop solve per frequency, the broken
//! loops from the input-side sensitivity; `cargo run --release -p idtool-specs --example profile`
//! prints the CPU time per grading).

use criterion::{Criterion, criterion_group, criterion_main};
use idtool_lti::diagram::file::{from_file, no_vehicles};
use idtool_specs::set::Options;
use idtool_specs::{Library, SpecSet};
use std::hint::black_box;
use std::path::Path;

fn grade(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let lib = Library::from_dir(&root.join("specs")).unwrap();
    let text = std::fs::read_to_string(root.join("specs/sets/evtol-inner.toml")).unwrap();
    let set = SpecSet::parse(&text, "evtol-inner.toml").unwrap();
    let path = root.join("specs/diagrams/evtol-hover-inner.toml");
    let base = from_file(&path, &no_vehicles).unwrap();
    c.bench_function("grade evtol-inner set (30 bindings, 38 points, 3 axes)", |b| {
        b.iter(|| {
            // A fresh copy each time (a clone starts with an empty response cache): an optimiser
            // changes gains, so nothing may be reused across evaluations.
            let d = base.clone();
            black_box(set.grade(&lib, &d, Options::default()).unwrap())
        })
    });
    c.bench_function("read the diagram file", |b| b.iter(|| black_box(from_file(&path, &no_vehicles).unwrap())));
}

criterion_group!(benches, grade);
criterion_main!(benches);
