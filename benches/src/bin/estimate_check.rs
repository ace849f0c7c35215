//! Size estimate check: [`resgen_codegen::estimate::estimate`] against the size of the emitted
//! `src/lib.rs` for the checked-in robots and for synthetic chains and trees, as a markdown table
//! (with the structural terms the estimate is fitted on: `Σ d`, `Σ d²`, `Σ d³` over the bodies'
//! depths, `Σ d` over the frames).
//!
//! ```sh
//! cargo run --release -p resgen-benches --bin estimate_check          # robots up to 30 DoF
//! cargo run --release -p resgen-benches --bin estimate_check -- 50    # up to 50 DoF
//! ```

use resgen_benches::{panda_robot, serial_chain, workspace_root};
use resgen_codegen::emit::krate::{Mode, lib_rs};
use resgen_codegen::estimate::{GENERATED_SIZE_LIMIT, GENERATED_SIZE_WARNING, estimate};
use resgen_codegen::model::{Selection, derive};
use resgen_runtime::Robot;
use resgen_runtime::parse::{LoadOptions, load};
use resgen_runtime::sample_models::{TreeOptions, random_tree};

fn depth(robot: &Robot, body: Option<usize>) -> usize {
    let mut d = 0;
    let mut k = body;
    while let Some(i) = k {
        d += 1;
        k = robot.parent(i);
    }
    d
}

fn row(label: &str, robot: &Robot) {
    let n = robot.dof();
    let s = |p: u32| -> usize { (0..n).map(|i| depth(robot, Some(i)).pow(p)).sum() };
    let sf: usize = robot.frames().iter().map(|f| depth(robot, f.body)).sum();
    let d = derive(robot, Selection::default());
    let bytes = match lib_rs(robot, &d, "x", Mode::Crate) {
        Ok(src) => src.lib_rs.len(),
        Err(e) => {
            eprintln!("error: {label}: {e}");
            return;
        }
    };
    let est = estimate(robot).lib_rs_bytes;
    println!(
        "| {label} | {n} | {} | {} | {} | {sf} | {bytes} | {est} | {:.2} |",
        s(1),
        s(2),
        s(3),
        est as f64 / bytes as f64
    );
}

fn main() {
    let max: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(30);
    println!("| robot | DoF | Σd | Σd² | Σd³ | Σd frames | lib.rs (bytes) | estimate (bytes) | estimate / actual |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    row("panda", &panda_robot());
    for f in ["ur5.urdf", "puma560.toml", "yumi_left.toml", "double_pendulum.urdf"] {
        let path = workspace_root().join("robots").join(f);
        if let Ok(r) = load(&path, &LoadOptions::default()) {
            row(f, &r);
        }
    }
    for (chain, sizes) in
        [(1.0, &[2usize, 4, 7, 10, 15, 20, 30, 40, 50][..]), (0.6, &[10, 20, 30, 50]), (0.2, &[20, 50])]
    {
        for &n in sizes.iter().filter(|&&n| n <= max) {
            for (seed, oblique) in [(7, true), (11, false)] {
                let o = TreeOptions { chain, oblique_axes: oblique, ..Default::default() };
                match random_tree(n, seed, o) {
                    Ok(r) => row(&format!("random_tree({n}, {seed}, chain {chain}, oblique {oblique})"), &r),
                    Err(e) => eprintln!("error: random tree: {e}"),
                }
            }
        }
    }
    // Where the limits fall: the estimate alone for longer chains (nothing derived).
    println!("\n| chain (`serial_chain(n, true)`) | estimate (MB) | estimated memory (MB) | generate |");
    println!("|---:|---:|---:|---|");
    for n in [25, 30, 40, 50, 55, 60, 70, 100, 200] {
        let e = estimate(&serial_chain(n, true));
        let verdict = if e.lib_rs_bytes > GENERATED_SIZE_LIMIT {
            "refused"
        } else if e.lib_rs_bytes > GENERATED_SIZE_WARNING {
            "warning"
        } else {
            "ok"
        };
        println!("| {n} | {:.1} | {:.0} | {verdict} |", e.lib_rs_bytes as f64 / 1e6, e.memory_bytes as f64 / 1e6);
    }
}
