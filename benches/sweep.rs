//! `quasiflex sweep` on one and on two worker threads, so that the speed-up reads from one run
//! (issue 13: at least 1.8× on 2 cores). The grid is the issue's: `scenes/slew.toml` with 16
//! torque amplitudes × 2, 4 and 8 modes (48 runs of a few ms each); each sample builds the
//! thread pool and runs every case, as `quasiflex sweep` does, without the journal's writes.
//! Run on a quiet machine: `cargo bench -p quasiflex --bench sweep`.

use divan::Bencher;
use quasiflex::sweep::Grid;
use std::path::Path;

fn main() {
    divan::main();
}

#[divan::bench(args = [1, 2], sample_count = 10, sample_size = 1)]
fn slew_16x3(bencher: Bencher, threads: usize) {
    let scene = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/slew.toml"));
    let vary = [
        "torque.amplitude=0.5..2.0:16".to_string(),
        "modes=2,4,8".to_string(),
    ];
    let grid = Grid::new(&quasiflex_bodies::REGISTRY, scene, &vary).expect("the grid");
    bencher.bench_local(|| grid.csv(Some(threads)).expect("the sweep"));
}
