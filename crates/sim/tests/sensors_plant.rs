//! Sensors (noise statistics, bias, delay, sensor frame) and plant deviations.
mod common;

use common::*;
use nalgebra::{Matrix3, Vector3};
use sim::{ContactModel, Measurement, PlantConfig, SensorConfig, SimConfig, Simulator};

fn rot(m: &Measurement) -> Matrix3<f64> {
    let r = m.frame_rotation;
    Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2])
}

#[test]
fn ideal_sensor_reads_the_true_state_and_force_in_sensor_frame() {
    for rpy in [[0.0, 0.0, 0.0], [0.3, -0.7, 1.9]] {
        let cfg = SimConfig { sensors: SensorConfig { sensor_frame_rotation_rpy: rpy, ..SensorConfig::default() }, ..SimConfig::default() };
        let mut s = sim_with(cfg);
        let tau = pressing_torque(&shipped_arm(), &Q0, 10.0);
        s.advance(&tau, 0.05).unwrap();
        let mut m = Measurement::new(4);
        s.measure(&mut m);
        assert_eq!(m.t, s.time());
        assert_eq!(&m.q[..], s.q());
        assert_eq!(&m.v[..], s.v());
        // world force = R · f_sensor = λ n
        let fw = rot(&m) * Vector3::from(m.force);
        assert!((fw - Vector3::new(0.0, 0.0, s.lambda())).norm() < 1e-12, "{fw:?} vs λ {}", s.lambda());
        assert!(s.lambda() > 9.0);
        assert_eq!(m.torque, [0.0; 3]);
        // rotation is orthonormal and equals world_R_tool · tool_R_sensor
        let r = rot(&m);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        let mut d = arm::Data::new(&shipped_arm());
        arm::compute_all_terms(&shipped_arm(), &mut d, s.q(), s.v());
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        // URDF rpy = Rz(y) Ry(p) Rx(r), written out element by element
        let t_r_s = Matrix3::new(
            cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr,
        );
        assert!((d.tool_rotation * t_r_s - r).norm() < 1e-12);
    }
}

#[test]
fn noise_statistics_and_bias() {
    let sensors = SensorConfig {
        q_noise_std: 1e-3,
        v_noise_std: 2e-2,
        force_noise_std: 0.5,
        torque_noise_std: 0.05,
        force_bias: [1.0, -2.0, 0.5],
        ..SensorConfig::default()
    };
    let mut s = sim_with(SimConfig { sensors, seed: 11, ..SimConfig::default() });
    let tau = pressing_torque(&shipped_arm(), &Q0, 10.0);
    s.step(&tau).unwrap();
    let f_true = rot_free_force(&mut s);
    let mut m = Measurement::new(4);
    let n = 20_000;
    let (mut sq, mut sq2, mut sf, mut sf2, mut st2, mut sv2) = (0.0, 0.0, [0.0; 3], [0.0; 3], 0.0, 0.0);
    for _ in 0..n {
        s.measure(&mut m);
        let e = m.q[1] - s.q()[1];
        sq += e;
        sq2 += e * e;
        sv2 += (m.v[2] - s.v()[2]).powi(2);
        for a in 0..3 {
            let ef = m.force[a] - f_true[a];
            sf[a] += ef;
            sf2[a] += ef * ef;
        }
        st2 += m.torque[0] * m.torque[0];
    }
    let nf = n as f64;
    let std = |s2: f64, mean: f64| (s2 / nf - mean * mean).sqrt();
    assert!((sq / nf).abs() < 5.0 * 1e-3 / nf.sqrt());
    assert!((std(sq2, sq / nf) / 1e-3 - 1.0).abs() < 0.03);
    assert!(((sv2 / nf).sqrt() / 2e-2 - 1.0).abs() < 0.03);
    assert!(((st2 / nf).sqrt() / 0.05 - 1.0).abs() < 0.03);
    for a in 0..3 {
        let mean = sf[a] / nf;
        assert!((mean - [1.0, -2.0, 0.5][a]).abs() < 5.0 * 0.5 / nf.sqrt(), "bias axis {a}: {mean}");
        assert!((std(sf2[a], mean) / 0.5 - 1.0).abs() < 0.03);
    }
}

/// The noise-free sensor-frame force at the current state (a twin simulator without
/// sensor imperfections, same plant and inputs).
fn rot_free_force(s: &mut Simulator) -> [f64; 3] {
    let mut m = Measurement::new(4);
    let cfg = SimConfig { sensors: SensorConfig::default(), ..s.config().clone() };
    let mut c = Simulator::new(&shipped_arm(), table(), cfg).unwrap();
    c.reset(&Q0, &[0.0; 4]).unwrap();
    c.step(&pressing_torque(&shipped_arm(), &Q0, 10.0)).unwrap();
    c.measure(&mut m);
    assert_eq!(c.q(), s.q());
    m.force
}

#[test]
fn delay_returns_the_past_state_with_its_stamp() {
    let delay = 2.5e-3;
    let mut s = sim_with(SimConfig { sensors: SensorConfig { delay_s: delay, ..SensorConfig::default() }, ..SimConfig::default() });
    let tau = pressing_torque(&shipped_arm(), &Q0, 10.0);
    let mut tau2 = tau.clone();
    tau2[0] += 1.0;
    let mut hist: Vec<(f64, Vec<f64>, f64)> = vec![(0.0, s.q().to_vec(), s.lambda())];
    let mut m = Measurement::new(4);
    for k in 0..200 {
        s.step(if k < 100 { &tau } else { &tau2 }).unwrap();
        hist.push((s.time(), s.q().to_vec(), s.lambda()));
        s.measure(&mut m);
        let want_t = s.time() - delay;
        if want_t < 0.0 {
            assert_eq!(m.t, 0.0, "before the history reaches back: the oldest sample");
            continue;
        }
        let (t, q, lam) = hist.iter().rev().find(|(t, _, _)| *t <= want_t + 1e-12).unwrap();
        assert!((m.t - t).abs() < 1e-15 && (m.t - want_t).abs() < 1e-12, "stamp {} want {}", m.t, want_t);
        assert_eq!(&m.q, q);
        let fw = rot(&m) * Vector3::from(m.force);
        assert!((fw[2] - lam).abs() < 1e-12 && fw[0].abs() < 1e-12);
    }
    assert!(s.time() - m.t > 2.4e-3);
}

#[test]
fn plant_mass_scaling_payload_and_friction() {
    let nominal = shipped_arm();
    let q = [0.3, -0.4, 0.6, 0.2];
    let v = [0.2, -0.1, 0.3, -0.4];
    let mut dn = arm::Data::new(&nominal);
    arm::compute_all_terms(&nominal, &mut dn, &q, &v);

    // uniform scaling of masses and inertias scales M, C and g exactly
    let cfg = SimConfig { plant: PlantConfig { mass_scale: 1.3, inertia_scale: 1.3, ..PlantConfig::default() }, ..SimConfig::default() };
    let s = Simulator::new(&nominal, table(), cfg).unwrap();
    let mut dp = arm::Data::new(s.plant_model());
    arm::compute_all_terms(s.plant_model(), &mut dp, &q, &v);
    assert!((&dp.mass_matrix - &dn.mass_matrix * 1.3).amax() < 1e-12);
    assert!((&dp.bias - &dn.bias * 1.3).amax() < 1e-12);

    // a point payload m at the tool origin adds m·|g|·J_zᵀ to the gravity torque
    let mp = 0.7;
    let cfg = SimConfig { plant: PlantConfig { payload_mass: mp, ..PlantConfig::default() }, ..SimConfig::default() };
    let s = Simulator::new(&nominal, table(), cfg).unwrap();
    let mut dp = arm::Data::new(s.plant_model());
    arm::compute_all_terms(s.plant_model(), &mut dp, &q, &v);
    for i in 0..4 {
        let want = dn.gravity_torque[i] + mp * 9.81 * dn.tool_jacobian[(2, i)];
        assert!((dp.gravity_torque[i] - want).abs() < 1e-12, "joint {i}");
    }
    // ... and m·J_linᵀ J_lin to the mass matrix
    let jl = dn.tool_jacobian.rows(0, 3).into_owned();
    assert!((&dp.mass_matrix - (&dn.mass_matrix + jl.transpose() * &jl * mp)).amax() < 1e-12);

    // friction: τ_f = −b v − c tanh(v/ε), one value broadcast or per joint
    let cfg = SimConfig {
        contact: ContactModel::Compliant { stiffness: 0.0, damping: 0.0 },
        plant: PlantConfig { viscous: vec![0.5, 1.0, 1.5, 2.0], coulomb: vec![0.3], coulomb_smoothing: 0.1, ..PlantConfig::default() },
        ..SimConfig::default()
    };
    let mut s = Simulator::new(&nominal, table(), cfg).unwrap();
    s.reset(&q, &v).unwrap();
    for i in 0..4 {
        let want = -[0.5, 1.0, 1.5, 2.0][i] * v[i] - 0.3 * (v[i] / 0.1).tanh();
        assert!((s.friction_torque()[i] - want).abs() < 1e-15);
    }
    // friction dissipates: energy decreases monotonically with zero torque
    let mut e = s.energy();
    for _ in 0..50 {
        s.advance(&[0.0; 4], 0.01).unwrap();
        let e2 = s.energy();
        assert!(e2 < e + 1e-12, "{e2} > {e}");
        e = e2;
    }
}
