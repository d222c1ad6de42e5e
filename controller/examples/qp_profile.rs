#[path = "../tests/common/mod.rs"]
mod common;
use controller::wbc::{DenseSolve, QpSolverSettings};
fn main() {
    let r = common::ReferenceQp::load();
    let qp = r.structured();
    let s = QpSolverSettings::default();
    let mut d = DenseSolve::new(s.clone());
    let mut tot = vec![]; let mut cl = vec![]; let mut it = 0;
    for _ in 0..300 { let x = d.solve(&qp).unwrap(); tot.push(x.total_time_s*1e6); cl.push(x.clarabel_time_s*1e6); it = x.iterations; }
    tot.sort_by(f64::total_cmp); cl.sort_by(f64::total_cmp);
    println!("dense: total median {:.1} clarabel solve median {:.1} iters {it}", tot[150], cl[150]);
}
