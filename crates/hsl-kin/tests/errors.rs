//! Error variants, garbage inputs and the batched API.

use std::f64::consts::PI;

use hsl_kin::{
    BUILTIN_KINEMATICS_TOML, BUILTIN_LINK_FRAMES_TOML, ChainId, IkStatus, KinError, RobotModel,
    Side, parse_chains, to_rowmajor,
};
use nalgebra::{IsometryMatrix3, Point3, Rotation3, Translation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn model() -> RobotModel {
    RobotModel::builtin().unwrap()
}

fn pose(x: f64, y: f64, z: f64, r: Rotation3<f64>) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(Translation3::new(x, y, z), r)
}

#[test]
fn leg_unreachable_reports_the_excess_distance() {
    let m = model();
    // sole 0.2 m below the straight-leg sole: hip-ankle distance 0.52 m against 0.32 m of leg
    let t = pose(
        0.015,
        -0.061,
        -0.14 - 0.32 - 0.0526 - 0.2,
        Rotation3::identity(),
    );
    match m.leg(Side::Right).solve(&t) {
        Err(KinError::Unreachable { chain, by, .. }) => {
            assert_eq!(chain, "r_leg");
            assert!((by - 0.2).abs() < 1e-12, "by = {by}");
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
}

#[test]
fn straight_leg_is_solved_exactly() {
    let m = model();
    let c = m.chain(ChainId::LLeg);
    let t = c.chest_from_tip(&[0.0; 6]).unwrap();
    assert!((t.translation.vector - Vector3::new(0.015, 0.061, -0.5126)).norm() < 1e-15);
    let q = m.leg(Side::Left).solve_nearest(&t, &[0.1; 6]).unwrap();
    assert!(q.iter().all(|v| v.abs() < 1e-12), "{q:?}");
}

#[test]
fn non_finite_targets_are_rejected() {
    let m = model();
    let ok = m
        .chain(ChainId::RLeg)
        .chest_from_tip(&[0.0, 0.0, -0.5, 1.0, -0.5, 0.0])
        .unwrap();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for k in 0..16 {
            let mut a = to_rowmajor(&ok);
            a[k] = bad;
            match m.leg(Side::Right).solve_rowmajor(&a) {
                Err(KinError::NonFinite { .. }) => {}
                other => panic!("entry {k} = {bad}: expected NonFinite, got {other:?}"),
            }
        }
        let p = Point3::new(bad, 0.1, 0.0);
        assert!(matches!(
            m.arm(Side::Left).solve(&p),
            Err(KinError::NonFinite { .. })
        ));
        assert!(matches!(
            m.head().look_at(&p),
            Err(KinError::NonFinite { .. })
        ));
    }
}

#[test]
fn non_rigid_targets_are_rejected() {
    let m = model();
    let ok = to_rowmajor(
        &m.chain(ChainId::RLeg)
            .chest_from_tip(&[0.0, 0.0, -0.5, 1.0, -0.5, 0.0])
            .unwrap(),
    );
    let mut scaled = ok;
    scaled[0] *= 1.01;
    let mut mirrored = ok;
    for v in &mut mirrored[8..11] {
        *v = -*v;
    }
    let mut bottom = ok;
    bottom[14] = 0.5;
    for (what, a) in [
        ("scaled", scaled),
        ("mirrored", mirrored),
        ("bottom row", bottom),
    ] {
        match m.leg(Side::Right).solve_rowmajor(&a) {
            Err(KinError::NotRigid { .. }) => {}
            other => panic!("{what}: expected NotRigid, got {other:?}"),
        }
    }
}

#[test]
fn out_of_limit_target_names_the_joint() {
    let m = model();
    let c = m.chain(ChainId::RLeg);
    // hip yaw 1.5 rad, limit 0.785 rad: no branch is within the limits
    let t = c.chest_from_tip(&[1.5, 0.0, -0.3, 0.6, -0.3, 0.0]).unwrap();
    let sols = m.leg(Side::Right).solve(&t).unwrap();
    assert!(!sols.any_within_limits());
    match m.leg(Side::Right).solve_nearest(&t, &[0.0; 6]) {
        Err(KinError::OutsideLimits {
            chain,
            joint,
            value,
            limit,
            by,
        }) => {
            assert_eq!(chain, "r_leg");
            assert_eq!(joint, "r_hip_yaw");
            assert!(
                (value - 1.5).abs() < 1e-9 && (limit - PI / 4.0).abs() < 1e-12,
                "{value} {limit}"
            );
            assert!((by - (1.5 - PI / 4.0)).abs() < 1e-9, "by = {by}");
        }
        other => panic!("expected OutsideLimits, got {other:?}"),
    }
}

#[test]
fn leg_singular_when_the_hip_is_on_the_ankle_roll_axis() {
    let m = model();
    let t0 = m.chain(ChainId::RLeg).chest_from_tip(&[0.0; 6]).unwrap();
    // turn the foot about the ankle centre so that the roll axis (x at zero) points up through the hip
    let ankle = Vector3::new(0.015, -0.061, -0.46);
    let turn = Translation3::from(ankle)
        * Rotation3::from_euler_angles(0.0, -PI / 2.0, 0.0)
        * Translation3::from(-ankle);
    let t = nalgebra::convert::<_, IsometryMatrix3<f64>>(turn) * t0;
    assert!(
        matches!(m.leg(Side::Right).solve(&t), Err(KinError::Singular { .. })),
        "{:?}",
        m.leg(Side::Right).solve(&t)
    );
}

#[test]
fn arm_and_head_errors() {
    let m = model();
    // hand 1 m from the shoulder
    match m.arm(Side::Right).solve(&Point3::new(1.0, -0.12416, 0.152)) {
        Err(KinError::Unreachable { by, .. }) => {
            assert!((by - (1.0 - 0.02278 - 0.173 - 0.21148)).abs() < 1e-9)
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    // a target on the tilt axis is closer to it than the camera height
    assert!(matches!(
        m.head().look_at(&Point3::new(-0.0013, 0.0, 0.1952)),
        Err(KinError::Unreachable { .. })
    ));
    // a target straight above the pan axis leaves the pan undetermined
    assert!(matches!(
        m.head().look_at(&Point3::new(0.02, 0.0, 2.0)),
        Err(KinError::Singular { .. })
    ));
    // a target far in front: the front branch is within limits, the back branch is not
    let s = m.head().look_at(&Point3::new(3.0, 0.5, 0.0)).unwrap();
    assert_eq!(s.len(), 2);
    assert!(s.branches()[0].within_limits && !s.branches()[1].within_limits);
}

/// Random f64 bit patterns, huge values, NaN and infinities sprinkled, non-orthonormal and valid rotations
/// with absurd positions: no panic, never a NaN in a returned branch, and the batch agrees with the scalar API.
#[test]
fn garbage_sweep_never_panics_or_returns_nan() {
    let m = model();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN_POSITIVE,
        1e300,
        -1e-300,
        0.0,
    ];
    let n = 100_000;
    let mut targets = Vec::with_capacity(n);
    for k in 0..n {
        let mut a = [0.0f64; 16];
        match k % 5 {
            0 => a
                .iter_mut()
                .for_each(|v| *v = f64::from_bits(rng.random::<u64>())),
            1 => a.iter_mut().for_each(|v| *v = rng.random_range(-1e6..1e6)),
            2 => {
                let r = Rotation3::from_scaled_axis(
                    Vector3::new(rng.random(), rng.random(), rng.random()) * 3.0,
                );
                let p = Vector3::new(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.8..0.2),
                );
                a = to_rowmajor(&IsometryMatrix3::from_parts(p.into(), r));
                a[rng.random_range(0..16)] = specials[rng.random_range(0..specials.len())];
            }
            3 => {
                let r = Rotation3::from_scaled_axis(
                    Vector3::new(rng.random(), rng.random(), rng.random()) * 3.0,
                );
                let p = Vector3::new(
                    rng.random_range(-0.4..0.4),
                    rng.random_range(-0.4..0.4),
                    rng.random_range(-0.7..0.0),
                );
                a = to_rowmajor(&IsometryMatrix3::from_parts(p.into(), r));
                // non-orthonormal by a random amount
                a[rng.random_range(0..11)] += rng.random_range(-1e-3..1e-3);
            }
            _ => {
                // valid rigid transforms, reachable or not
                let r = Rotation3::from_scaled_axis(
                    Vector3::new(rng.random(), rng.random(), rng.random()) * 3.0,
                );
                let p = Vector3::new(
                    rng.random_range(-0.4..0.4),
                    rng.random_range(-0.4..0.4),
                    rng.random_range(-0.7..0.0),
                );
                a = to_rowmajor(&IsometryMatrix3::from_parts(p.into(), r));
            }
        }
        targets.push(a);
    }
    let mut out = vec![[0.0; 6]; n];
    let mut status = vec![IkStatus::Ok; n];
    for side in [Side::Right, Side::Left] {
        let ik = m.leg(side);
        ik.solve_batch_rowmajor(&targets, &[0.0; 6], &mut out, &mut status)
            .unwrap();
        let mut counts = [0usize; 6];
        for ((t, o), s) in targets.iter().zip(&out).zip(&status) {
            counts[*s as usize] += 1;
            assert!(o.iter().all(|v| v.is_finite()));
            match ik.solve_rowmajor(t) {
                Ok(sols) => {
                    assert!(!sols.is_empty());
                    for b in sols.branches() {
                        assert!(b.q.iter().all(|v| v.is_finite()), "NaN branch for {t:?}");
                    }
                    let want = if sols.any_within_limits() {
                        IkStatus::Ok
                    } else {
                        IkStatus::OutsideLimits
                    };
                    assert_eq!(*s, want);
                }
                Err(e) => {
                    let want = match e {
                        KinError::NonFinite { .. } => IkStatus::NonFinite,
                        KinError::NotRigid { .. } => IkStatus::NotRigid,
                        KinError::Unreachable { by, .. } => {
                            assert!(by.is_finite() && by > 0.0, "{e}");
                            IkStatus::Unreachable
                        }
                        KinError::Singular { .. } => IkStatus::Singular,
                        other => panic!("unexpected {other}"),
                    };
                    assert_eq!(*s, want);
                }
            }
        }
        // the SIMD flat batch gives bit-identical rows and statuses
        let flat: Vec<f64> = targets.iter().flatten().copied().collect();
        let mut outf = vec![0.0; 6 * n];
        let mut stf = vec![0u8; n];
        ik.solve_batch_flat(&flat, &[0.0; 6], &mut outf, &mut stf)
            .unwrap();
        for k in 0..n {
            assert_eq!(stf[k], status[k] as u8, "row {k}: {:?}", targets[k]);
            for i in 0..6 {
                assert_eq!(outf[6 * k + i].to_bits(), out[k][i].to_bits(), "row {k}");
            }
        }
        // the sweep exercised every path that it can reach
        assert!(
            counts[0] > 0 && counts[2] > 0 && counts[4] > 0 && counts[5] > 0,
            "{counts:?}"
        );
    }
    // arm and head on positions made of the same garbage
    for t in &targets {
        let p = Point3::new(t[3], t[7], t[11]);
        for ik in [m.arm(Side::Right), m.arm(Side::Left)] {
            if let Ok(s) = ik.solve(&p) {
                assert!(
                    s.branches()
                        .iter()
                        .all(|b| b.q.iter().all(|v| v.is_finite()))
                );
            }
        }
        if let Ok(s) = m.head().look_at(&p) {
            assert!(
                s.branches()
                    .iter()
                    .all(|b| b.q.iter().all(|v| v.is_finite()))
            );
        }
    }
}

#[test]
fn flat_batch_matches_scalar_nearest() {
    let m = model();
    let c = m.chain(ChainId::RLeg);
    let ik = m.leg(Side::Right);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n = 1000;
    let mut flat = Vec::with_capacity(16 * n);
    let mut qs = Vec::new();
    for _ in 0..n {
        let q: Vec<f64> = c
            .joints()
            .iter()
            .map(|j| rng.random_range(j.lower..=j.upper))
            .collect();
        flat.extend_from_slice(&to_rowmajor(&c.chest_from_tip(&q).unwrap()));
        qs.push(q);
    }
    let q_ref = [0.0, 0.0, -0.3, 0.6, -0.3, 0.0];
    let mut out = vec![0.0; 6 * n];
    let mut status = vec![0u8; n];
    ik.solve_batch_flat(&flat, &q_ref, &mut out, &mut status)
        .unwrap();
    for i in 0..n {
        let t: [f64; 16] = flat[16 * i..16 * i + 16].try_into().unwrap();
        let s = ik.solve_rowmajor(&t).unwrap();
        let want = s.nearest(&q_ref).unwrap().q;
        assert_eq!(status[i], IkStatus::Ok as u8);
        assert_eq!(&out[6 * i..6 * i + 6], &want);
    }
    // wrong lengths are typed errors, not panics
    assert!(matches!(
        ik.solve_batch_flat(&flat[1..], &q_ref, &mut out, &mut status),
        Err(KinError::BadLength { .. })
    ));
}

#[test]
fn arm_and_head_batches_take_one_reference_per_row() {
    let m = model();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let n = 500;
    // hand and look-at targets around the robot, some out of reach
    let t: Vec<f64> = (0..3 * n).map(|_| rng.random_range(-0.4..0.4)).collect();
    let arm = m.arm(Side::Left);
    let r3: Vec<f64> = (0..3 * n).map(|_| rng.random_range(-3.0..3.0)).collect();
    let (mut o, mut s) = (vec![0.0; 3 * n], vec![0u8; n]);
    arm.solve_batch_flat_refs(&t, &r3, &mut o, &mut s).unwrap();
    let head = m.head();
    let r2: Vec<f64> = (0..2 * n).map(|_| rng.random_range(-3.0..3.0)).collect();
    let (mut oh, mut sh) = (vec![0.0; 2 * n], vec![0u8; n]);
    head.look_at_batch_flat_refs(&t, &r2, &mut oh, &mut sh)
        .unwrap();
    for k in 0..n {
        let (mut o1, mut s1) = ([0.0; 3], [0u8]);
        let q: &[f64; 3] = r3[3 * k..3 * k + 3].try_into().unwrap();
        arm.solve_batch_flat(&t[3 * k..3 * k + 3], q, &mut o1, &mut s1)
            .unwrap();
        assert_eq!(
            (&o1[..], s1[0]),
            (&o[3 * k..3 * k + 3], s[k]),
            "arm row {k}"
        );
        let (mut o2, mut s2) = ([0.0; 2], [0u8]);
        let q: &[f64; 2] = r2[2 * k..2 * k + 2].try_into().unwrap();
        head.look_at_batch_flat(&t[3 * k..3 * k + 3], q, &mut o2, &mut s2)
            .unwrap();
        assert_eq!(
            (&o2[..], s2[0]),
            (&oh[2 * k..2 * k + 2], sh[k]),
            "head row {k}"
        );
    }
    assert!(s.contains(&(IkStatus::Ok as u8)) && s.contains(&(IkStatus::Unreachable as u8)));
    // the references must be one row or one per row
    let e = arm.solve_batch_flat_refs(&t, &r3[..6], &mut o, &mut s);
    assert!(
        matches!(
            e,
            Err(KinError::BadLength {
                what: "q_refs (3 or N*3)",
                ..
            })
        ),
        "{e:?}"
    );
    let e = head.look_at_batch_flat_refs(&t, &r2[..4], &mut oh, &mut sh);
    assert!(
        matches!(
            e,
            Err(KinError::BadLength {
                what: "q_refs (2 or N*2)",
                ..
            })
        ),
        "{e:?}"
    );
}

#[test]
fn parse_errors_are_typed() {
    assert!(matches!(
        parse_chains("chain = 3", "x.toml"),
        Err(KinError::Toml { .. })
    ));
    let bad_sign = BUILTIN_KINEMATICS_TOML.replacen("sign = -1", "sign = 2", 1);
    match parse_chains(&bad_sign, "k.toml") {
        Err(KinError::Invalid { source_name, what }) => {
            assert_eq!(source_name, "k.toml");
            assert!(
                what.contains("r_hip_roll") && what.contains("sign"),
                "{what}"
            );
        }
        other => panic!("{other:?}"),
    }
    let no_head = BUILTIN_KINEMATICS_TOML.replace("name = \"head\"", "name = \"neck\"");
    assert!(matches!(
        RobotModel::from_strs(&no_head, "k.toml", BUILTIN_LINK_FRAMES_TOML, "l.toml"),
        Err(KinError::Invalid { .. })
    ));
    let no_link = BUILTIN_LINK_FRAMES_TOML.replace("joint = \"head_tilt\"", "joint = \"r_knee\"");
    assert!(matches!(
        RobotModel::from_strs(BUILTIN_KINEMATICS_TOML, "k.toml", &no_link, "l.toml"),
        Err(KinError::Invalid { .. })
    ));
    assert!(matches!(
        RobotModel::from_files("/nonexistent/k.toml", "/nonexistent/l.toml"),
        Err(KinError::Io { kind: std::io::ErrorKind::NotFound, ref path, .. })
            if path.as_os_str() == "/nonexistent/k.toml"
    ));
    // the kind the operating system reported travels with the error (a directory is not a file)
    let dir = std::env::temp_dir();
    assert!(matches!(
        RobotModel::from_files(&dir, &dir),
        Err(KinError::Io {
            kind: std::io::ErrorKind::IsADirectory,
            ..
        })
    ));
    // a chain the leg solver cannot invert is refused up front
    let skew = BUILTIN_KINEMATICS_TOML.replacen("alpha = 1.5707963267948966", "alpha = 1.4", 1);
    assert!(matches!(
        RobotModel::from_strs(&skew, "k.toml", BUILTIN_LINK_FRAMES_TOML, "l.toml"),
        Err(KinError::UnsupportedChain { .. })
    ));
}

#[test]
fn fk_rejects_bad_input() {
    let m = model();
    let c = m.chain(ChainId::Head);
    assert!(matches!(
        c.chest_from_tip(&[0.0]),
        Err(KinError::BadLength { .. })
    ));
    assert!(matches!(
        c.chest_from_tip(&[0.0, f64::NAN]),
        Err(KinError::NonFinite { .. })
    ));
    let mut q = [0.0; 20];
    q[3] = f64::INFINITY;
    assert!(matches!(
        m.forward_all_vec(&q),
        Err(KinError::NonFinite { .. })
    ));
}

#[test]
fn rowmajor_fk_matches_isometry_fk() {
    let m = model();
    let q: [f64; 20] = std::array::from_fn(|i| 0.1 * (i as f64) - 0.9);
    let frames = m.forward_all_vec(&q).unwrap();
    let mut flat = vec![0.0; 16 * m.frame_count()];
    m.forward_all_rowmajor(&q, &mut flat).unwrap();
    for (f, o) in frames.iter().zip(flat.chunks_exact(16)) {
        assert_eq!(&to_rowmajor(f)[..], o);
    }
    assert!(matches!(
        m.forward_all_rowmajor(&q, &mut flat[1..]),
        Err(KinError::BadLength { .. })
    ));
}

#[cfg(feature = "parallel")]
#[test]
fn parallel_batch_matches_serial_batch() {
    let m = model();
    let c = m.chain(ChainId::LLeg);
    let ik = m.leg(Side::Left);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let n = 1001;
    let mut flat = Vec::with_capacity(16 * n);
    for k in 0..n {
        let q: Vec<f64> = c
            .joints()
            .iter()
            .map(|j| rng.random_range(j.lower..=j.upper))
            .collect();
        let mut t = to_rowmajor(&c.chest_from_tip(&q).unwrap());
        if k % 10 == 0 {
            t[11] -= 1.0; // unreachable rows too
        }
        flat.extend_from_slice(&t);
    }
    let (mut o1, mut s1) = (vec![0.0; 6 * n], vec![0u8; n]);
    let (mut o2, mut s2) = (vec![0.0; 6 * n], vec![0u8; n]);
    ik.solve_batch_flat(&flat, &[0.0; 6], &mut o1, &mut s1)
        .unwrap();
    for threads in [1, 2, 3, 7] {
        ik.solve_batch_flat_par(&flat, &[0.0; 6], &mut o2, &mut s2, threads)
            .unwrap();
        assert_eq!(o1, o2);
        assert_eq!(s1, s2);
    }
    assert!(s1.contains(&(IkStatus::Unreachable as u8)));
    // one reference per row: the threaded split hands each thread its rows' references
    let refs: Vec<f64> = (0..6 * n).map(|_| rng.random_range(-3.0..3.0)).collect();
    ik.solve_batch_flat_refs(&flat, &refs, &mut o1, &mut s1)
        .unwrap();
    for threads in [1, 2, 3, 7] {
        ik.solve_batch_flat_refs_par(&flat, &refs, &mut o2, &mut s2, threads)
            .unwrap();
        assert_eq!(o1, o2);
        assert_eq!(s1, s2);
    }
    // the f32 kernel likewise, threaded or not, with a shared or per-row reference
    let (mut f1, mut t1) = (vec![0.0; 6 * n], vec![0u8; n]);
    let (mut f2, mut t2) = (vec![0.0; 6 * n], vec![0u8; n]);
    ik.solve_batch_flat_f32(&flat, &[0.0; 6], &mut f1, &mut t1)
        .unwrap();
    ik.solve_batch_flat_refs_f32(&flat, &refs, &mut f2, &mut t2)
        .unwrap();
    assert!(t1.contains(&(IkStatus::Unreachable as u8)) && t2.contains(&0));
    for threads in [1, 2, 3, 7] {
        ik.solve_batch_flat_f32_par(&flat, &[0.0; 6], &mut o2, &mut s2, threads)
            .unwrap();
        assert_eq!((&f1, &t1), (&o2, &s2));
        ik.solve_batch_flat_refs_f32_par(&flat, &refs, &mut o2, &mut s2, threads)
            .unwrap();
        assert_eq!((&f2, &t2), (&o2, &s2));
    }
    // row by row with the shared-reference API gives the same
    for k in (0..n).step_by(37) {
        let (mut o, mut s) = ([0.0; 6], [0u8; 1]);
        let r: &[f64; 6] = refs[6 * k..6 * k + 6].try_into().unwrap();
        ik.solve_batch_flat(&flat[16 * k..16 * k + 16], r, &mut o, &mut s)
            .unwrap();
        assert_eq!(&o[..], &o1[6 * k..6 * k + 6]);
        assert_eq!(s[0], s1[k]);
    }
    // a reference array of the wrong length is a typed error, serial or threaded
    for e in [
        ik.solve_batch_flat_refs(&flat, &refs[..6 * n - 1], &mut o1, &mut s1),
        ik.solve_batch_flat_refs_par(&flat, &refs[6..], &mut o1, &mut s1, 2),
    ] {
        assert!(
            matches!(
                e,
                Err(KinError::BadLength {
                    what: "q_refs (N*6)",
                    ..
                })
            ),
            "{e:?}"
        );
    }
}
