//! `quasiflex sweep` on one and on two worker threads, so that the speed-up reads from one run
//! (the target: at least 1.8× on 2 cores). `slew_16x3` is the reference grid: `scenes/slew.toml`
//! with 16 torque amplitudes × 2, 4 and 8 modes (48 runs of a few ms each); `slew_64x3` has 64
//! amplitudes, so that the last case to finish (the tail a second thread cannot share) is a
//! smaller part of the run. Each sample builds the thread pool and runs every case, as
//! `quasiflex sweep` does, without the journal's writes; the grid is checked once, outside.
//! Run on a quiet machine: `cargo bench -p quasiflex --bench sweep`.

use divan::Bencher;
use quasiflex::sweep::Grid;
use std::path::Path;

fn main() {
    divan::main();
}

fn grid(amplitudes: usize) -> Grid {
    let scene = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/slew.toml"));
    let vary = [
        format!("torque.amplitude=0.5..2.0:{amplitudes}"),
        "modes=2,4,8".to_string(),
    ];
    Grid::new(&quasiflex_bodies::REGISTRY, scene, &vary).expect("the grid")
}

#[divan::bench(args = [1, 2], sample_count = 10, sample_size = 1)]
fn slew_16x3(bencher: Bencher, threads: usize) {
    let grid = grid(16);
    bencher.bench_local(|| grid.csv(Some(threads)).expect("the sweep"));
}

#[divan::bench(args = [1, 2], sample_count = 10, sample_size = 1)]
fn slew_64x3(bencher: Bencher, threads: usize) {
    let grid = grid(64);
    bencher.bench_local(|| grid.csv(Some(threads)).expect("the sweep"));
}
