//! `hsim bench`'s reference loop alone, as a process of its own, to time it beside the C loop
//! of scripts/bench/plain_loop.c (docs/performance.md):
//!
//! ```sh
//! cargo run --release -p hsim-cli --example reference_loop -- 1500 32   # T_FINAL STEPS_PER_PERIOD
//! ```

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let t_final = args.first().map_or(Ok(1500.0), |a| a.parse::<f64>());
    let per = args.get(1).map_or(Ok(32), |a| a.parse::<usize>());
    let (Ok(t_final), Ok(per)) = (t_final, per) else {
        return usage();
    };
    if t_final.is_nan() || t_final <= 0.0 || per == 0 {
        return usage();
    }
    let r = hsim::bench::reference_point_mass(t_final, per);
    let [x1, x2, x3, x4] = r.x;
    println!("{} steps, x = {x1:.9} {x2:.9} {x3:.9} {x4:.9}", r.steps);
    ExitCode::SUCCESS
}

fn usage() -> ExitCode {
    eprintln!("usage: reference_loop [T_FINAL > 0] [STEPS_PER_PERIOD >= 1]");
    ExitCode::from(2)
}
