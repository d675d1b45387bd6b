//! The evaluation paths allocate nothing: a counting global allocator around each call.
mod common;


use arm::*;
use nalgebra::Vector3;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

use alloc_count::count as allocations;

#[test]
fn evaluation_paths_allocate_nothing() {
    // The counter works:
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);

    let model = common::shipped_arm();
    let mut d = Data::new(&model);
    let plane = Plane::new(Vector3::z(), 0.05).unwrap();
    let part = Partition::new(&model, "shoulder").unwrap();
    let mut t = PlaneTerms::new(&model);
    let mut r = Reduced::new(&model, 1);
    let (q, v, a) = ([0.3, -0.5, 0.9, 0.4], [0.4, -0.3, 0.8, 1.0], [1.0, -2.0, 0.5, 0.1]);
    let mut sink = 0.0;
    let n = allocations(|| {
        for _ in 0..10 {
            compute_all_terms(&model, &mut d, &q, &v);
            plane.terms(&d, &mut t);
            compute_reduced(&model, &d, &t, &part, &v, &mut r);
            compute_coriolis_matrix(&model, &mut d, &q, &v);
            compute_c_lambda(&d, &plane, &part, &mut r);
            sink += rnea(&model, &mut d, &q, &v, &a)[0];
            sink += crba(&model, &mut d, &q)[(0, 0)];
            sink += nonlinear_effects(&model, &mut d, &q, &v)[1];
            sink += compute_gravity(&model, &mut d, &q)[1];
            forward_kinematics(&model, &mut d, &q);
            compute_tool_jacobian(&model, &mut d, &q);
            sink += link_pose(&model, &d, LinkId::clone(&model.link_id("ft_sensor").unwrap())).0.x;
            // Wrong lengths: NaN, still no allocation and no panic.
            compute_all_terms(&model, &mut d, &q[..3], &v);
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "evaluation paths allocated {n} times");
}
