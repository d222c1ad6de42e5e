//! The algorithms allocate nothing once `Data` exists (STYLE: no allocation in hot
//! loops). A counting global allocator watches every call.

use model::nalgebra::{DVector, Matrix6xX};
use model::{atlas, Data, Force, ReferenceFrame};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn algorithms_do_not_allocate() {
    let m = atlas::model().unwrap();
    let mut d = Data::new(&m);
    let mut q = model::neutral(&m);
    q[2] = 0.9;
    q[7 + 21] = 0.4;
    let v = DVector::from_fn(m.nv, |i, _| 0.1 * i as f64);
    let a = DVector::from_fn(m.nv, |i, _| -0.05 * i as f64);
    let fext = vec![Force::zero(); m.bodies.len()];
    let mut j = Matrix6xX::zeros(m.nv);
    let foot = m.frame_id("l_sole").unwrap();
    let lwa = ReferenceFrame::LocalWorldAligned;
    let mut qn = q.clone();
    let mut run = |d: &mut Data| {
        model::forward_kinematics(&m, d, &q).unwrap();
        model::forward_kinematics_velocity(&m, d, &q, &v).unwrap();
        model::forward_kinematics_acceleration(&m, d, &q, &v, Some(&a)).unwrap();
        model::update_frame_placements(&m, d);
        model::rnea(&m, d, &q, &v, &a, Some(&fext)).unwrap();
        model::nonlinear_effects(&m, d, &q, &v).unwrap();
        model::gravity_torque(&m, d, &q).unwrap();
        model::crba(&m, d, &q).unwrap();
        model::centroidal_map_and_bias(&m, d, &q, &v).unwrap();
        model::compute_all_terms(&m, d, &q, &v).unwrap();
        model::frame_jacobian(&m, d, foot, lwa, &mut j).unwrap();
        model::frame_jdot_v(&m, d, foot, lwa).unwrap();
        model::compute_frame_jacobian(&m, d, &q, foot, ReferenceFrame::Local, &mut j).unwrap();
        model::center_of_mass_velocity(&m, d, &q, &v).unwrap();
        model::com_jacobian(&m, d, &q).unwrap();
        model::aba(&m, d, &q, &v, &a, None).unwrap();
        model::integrate_into(&m, &q, &v, 1e-3, &mut qn).unwrap();
    };
    run(&mut d);
    // The counter does see allocations.
    let c0 = ALLOCS.load(Ordering::SeqCst);
    let probe = std::hint::black_box(vec![0u8; 64]);
    assert!(ALLOCS.load(Ordering::SeqCst) > c0);
    drop(probe);
    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..10 {
        run(&mut d);
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations during algorithm calls");
}
