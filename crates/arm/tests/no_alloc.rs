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

/// Every evaluation path on the 7-DOF Panda (fingers locked and lumped): the model, every
/// surface kind (height fields and the custom surface through `Arc<dyn …>`), m = 1 and
/// m = 2 (general and plane APIs), the Coriolis matrix and Cλ.
#[test]
fn panda_evaluation_paths_allocate_nothing() {
    let model = common::panda();
    let mut d = Data::new(&model);
    let q = common::panda_q(&[0.5, 0.3, 0.5, 0.4, 0.5, 0.6, 0.5]);
    let v = [0.4, -0.3, 0.8, 1.0, -0.2, 0.5, 0.3];
    let a = [1.0, -2.0, 0.5, 0.1, 0.3, -0.4, 0.2];
    let kinds = common::every_surface_kind();
    let mut cons: Vec<Constraint> = kinds.iter().map(|(_, s)| Constraint::single(s.clone())).collect();
    cons.push(Constraint::groove(kinds[1].1.clone(), kinds[6].1.clone()));
    cons.push(Constraint::groove(kinds[8].1.clone(), kinds[0].1.clone()));
    let parts: Vec<Partition> = cons
        .iter()
        .map(|c| if c.m() == 1 { Partition::new(&model, "panda_joint2").unwrap() } else { Partition::with_joints(&model, &["panda_joint2", "panda_joint4"]).unwrap() })
        .collect();
    let mut terms: Vec<ConstraintTerms> = cons.iter().map(|c| ConstraintTerms::new(&model, c)).collect();
    let mut red: Vec<Reduced> = cons.iter().map(|c| Reduced::new(&model, c.m())).collect();
    let plane = Plane::new(Vector3::z(), 0.1).unwrap();
    let mut pt = PlaneTerms::new(&model);
    let mut r1 = Reduced::new(&model, 1);
    let p1 = Partition::new(&model, "panda_joint4").unwrap();
    let finger = model.link_id("panda_leftfinger").unwrap();
    let mut sink = 0.0;
    let n = allocations(|| {
        for _ in 0..5 {
            compute_all_terms(&model, &mut d, &q, &v);
            for (i, c) in cons.iter().enumerate() {
                c.terms(&d, &mut terms[i]);
                compute_reduced_terms(&model, &d, &terms[i], &parts[i], &v, &mut red[i]);
            }
            plane.terms(&d, &mut pt);
            compute_reduced(&model, &d, &pt, &p1, &v, &mut r1);
            compute_coriolis_matrix(&model, &mut d, &q, &v);
            for (i, _) in cons.iter().enumerate() {
                compute_c_lambda_terms(&d, &terms[i], &parts[i], &mut red[i]);
                sink += red[i].c_lambda[(0, 0)] + red[i].z[(0, 0)];
            }
            compute_c_lambda(&d, &plane, &p1, &mut r1);
            sink += rnea(&model, &mut d, &q, &v, &a)[0];
            sink += crba(&model, &mut d, &q)[(0, 0)];
            sink += nonlinear_effects(&model, &mut d, &q, &v)[1];
            sink += compute_gravity(&model, &mut d, &q)[1];
            forward_kinematics(&model, &mut d, &q);
            compute_tool_jacobian(&model, &mut d, &q);
            sink += link_pose(&model, &d, finger).0.x;
            // Wrong lengths and mismatched workspaces: NaN, no allocation, no panic.
            compute_all_terms(&model, &mut d, &q[..3], &v);
            cons[0].terms(&d, &mut terms[cons.len() - 1]);
            compute_reduced_terms(&model, &d, &terms[0], &parts[cons.len() - 1], &v, &mut red[0]);
        }
    });
    assert!(sink.is_finite(), "{sink}");
    assert_eq!(n, 0, "Panda evaluation paths allocated {n} times");
}
