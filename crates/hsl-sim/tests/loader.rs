//! URDF loading: validation errors name the element and file; STL meshes (ASCII, binary with a
//! "solid" header, scale) load; the real MRL-HSL meshes load when present.

use std::path::{Path, PathBuf};

use hsl_sim::description::Shape;
use hsl_sim::{Model, RobotDescription, SimError, SimOptions};

const INERTIAL: &str = r#"<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/>
  <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

fn link(name: &str) -> String {
    format!(r#"<link name="{name}">{INERTIAL}</link>"#)
}

fn joint(name: &str, ty: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{ty}"><parent link="{parent}"/><child link="{child}"/>
        <origin xyz="0 0 -0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
    )
}

fn robot(body: &str) -> String {
    format!(r#"<?xml version="1.0"?><robot name="t">{body}</robot>"#)
}

fn load(text: &str) -> Result<RobotDescription, SimError> {
    RobotDescription::from_str_with_base(text, "test.urdf", None)
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("hsl-sim-{tag}"));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn builtin_robot_loads_with_expected_structure() {
    let m = Model::builtin(SimOptions::default()).unwrap();
    let d = &m.description;
    assert_eq!(d.bodies.len(), 21);
    assert_eq!(d.joints.len(), 20);
    assert!(
        (d.total_mass() - 6.57269).abs() < 1e-9,
        "{}",
        d.total_mass()
    );
    for f in ["imu", "camera", "r_hand", "l_hand", "r_sole", "l_sole"] {
        assert!(d.frames.contains_key(f), "frame {f}");
    }
    // Soles 0.5126 m below the chest at q = 0: the chest starts at that height.
    assert!((m.initial_root_pose.translation.z - 0.5126).abs() < 1e-9);
    // IDs from robot.toml.
    assert_eq!(m.joint_params[m.joint_index("r_knee").unwrap()].id, 13);
    assert_eq!(
        m.joint_index_by_id(20).unwrap(),
        m.joint_index("head_tilt").unwrap()
    );
    // Armature N^2 J_rotor of an MX-106: the identified 0.02661 kg m^2 (Rhoban BAM), not the datasheet
    // model's 225^2 * 9e-8.
    let k = m.joint_index("l_knee").unwrap();
    assert!((m.joint_params[k].armature - 0.026609234235148084).abs() < 1e-12);
    assert_eq!(m.friction, 0.6);
}

#[test]
fn missing_file_is_io_error_naming_the_path() {
    let e = RobotDescription::from_file(Path::new("/nonexistent/robot.urdf")).unwrap_err();
    assert!(matches!(e, SimError::Io { .. }), "{e}");
    assert!(e.is_not_found());
    assert!(e.to_string().contains("/nonexistent/robot.urdf"));
}

#[test]
fn malformed_xml_is_reported_with_the_file() {
    let e = load("<robot name='x'><link name='a'>").unwrap_err();
    assert!(matches!(e, SimError::MalformedUrdf { .. }), "{e}");
    assert!(e.to_string().contains("test.urdf"));
}

#[test]
fn unknown_joint_type_names_the_joint() {
    let t = robot(&format!(
        "{}{}{}",
        link("a"),
        link("b"),
        joint("j1", "hinge", "a", "b")
    ));
    match load(&t).unwrap_err() {
        SimError::UnknownJointType {
            joint,
            joint_type,
            file,
        } => {
            assert_eq!(
                (joint.as_str(), joint_type.as_str(), file.as_str()),
                ("j1", "hinge", "test.urdf")
            );
        }
        e => panic!("{e}"),
    }
}

#[test]
fn missing_parent_and_child_links_are_named() {
    let t = robot(&format!(
        "{}{}",
        link("a"),
        joint("j1", "revolute", "nope", "a")
    ));
    match load(&t).unwrap_err() {
        SimError::MissingLink {
            joint, role, link, ..
        } => {
            assert_eq!(
                (joint.as_str(), role, link.as_str()),
                ("j1", "parent", "nope")
            )
        }
        e => panic!("{e}"),
    }
    let t = robot(&format!(
        "{}{}",
        link("a"),
        joint("j2", "revolute", "a", "ghost")
    ));
    match load(&t).unwrap_err() {
        SimError::MissingLink { role, link, .. } => {
            assert_eq!((role, link.as_str()), ("child", "ghost"))
        }
        e => panic!("{e}"),
    }
}

#[test]
fn cycle_is_rejected() {
    let t = robot(&format!(
        "{}{}{}{}{}{}",
        link("r"),
        link("a"),
        link("b"),
        joint("r_a", "revolute", "r", "a"),
        joint("a_b", "revolute", "a", "b"),
        joint("b_a", "revolute", "b", "a"),
    ));
    // `a` is the child of two joints; a pure cycle without a second parent:
    assert!(matches!(load(&t).unwrap_err(), SimError::NotATree { .. }));
    let t = robot(&format!(
        "{}{}{}{}",
        link("a"),
        link("b"),
        joint("a_b", "revolute", "a", "b"),
        joint("b_a", "revolute", "b", "a"),
    ));
    match load(&t).unwrap_err() {
        SimError::NotATree { reason, .. } => assert!(reason.contains("cycle"), "{reason}"),
        e => panic!("{e}"),
    }
}

#[test]
fn zero_and_negative_mass_are_rejected() {
    for m in ["0", "-1.5"] {
        let t = robot(&format!(
            r#"{}<link name="b"><inertial><mass value="{m}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>{}"#,
            link("a"),
            joint("j", "revolute", "a", "b")
        ));
        match load(&t).unwrap_err() {
            SimError::InvalidMass { link, mass, .. } => {
                assert_eq!(link, "b");
                assert_eq!(mass, m.parse::<f64>().unwrap());
            }
            e => panic!("{e}"),
        }
    }
}

#[test]
fn bad_inertia_is_rejected() {
    let cases = [
        // Negative moment: not positive definite.
        (
            r#"ixx="-0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01""#,
            "positive definite",
        ),
        // Positive definite but 0.001 + 0.001 < 0.01.
        (
            r#"ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01""#,
            "triangle",
        ),
    ];
    for (inertia, what) in cases {
        let t = robot(&format!(
            r#"<link name="a"><inertial><mass value="1"/><inertia {inertia}/></inertial></link>"#
        ));
        match load(&t).unwrap_err() {
            SimError::InvalidInertia { link, reason, .. } => {
                assert_eq!(link, "a");
                assert!(reason.contains(what), "{reason}");
            }
            e => panic!("{e}"),
        }
    }
}

#[test]
fn balance_inertia_mends_a_triangle_violation_with_a_warning() {
    // The CAD export of a third-party Darwin-OP has such a link (MP_NECK): with the option the
    // tensor becomes its mean moment about every axis, as MuJoCo's balanceinertia does.
    let t = robot(
        r#"<link name="a"><inertial><mass value="2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.009"/></inertial></link>"#,
    );
    let opts = hsl_sim::LoadOptions {
        balance_inertia: true,
        ..Default::default()
    };
    let d = RobotDescription::from_str_with(&t, "test.urdf", None, &opts).unwrap();
    let ev = d.bodies[0].mass_properties.principal_inertia();
    for m in [ev.x, ev.y, ev.z] {
        assert!((m - 0.004).abs() < 1e-15, "{ev:?}");
    }
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
    assert!(d.warnings[0].contains("`a`") && d.warnings[0].contains("balance_inertia"));
    // A valid tensor is kept as it is, without a warning; without the option the error says
    // which option mends it.
    let ok = robot(&link("a"));
    let d = RobotDescription::from_str_with(&ok, "test.urdf", None, &opts).unwrap();
    assert!(d.warnings.is_empty());
    assert!((d.bodies[0].mass_properties.principal_inertia().x - 0.01).abs() < 1e-15);
    let e = load(&t).unwrap_err();
    assert!(e.to_string().contains("balance_inertia"), "{e}");
}

#[test]
fn unreadable_mesh_is_a_mesh_error() {
    let dir = tmpdir("badmesh");
    std::fs::write(dir.join("junk.stl"), b"this is not an stl file").unwrap();
    for file in ["junk.stl", "missing.stl"] {
        // A visual mesh is left out with a warning (headless runs do not need it) ...
        let t = robot(&format!(
            r#"<link name="a">{INERTIAL}<visual><geometry><mesh filename="{file}"/></geometry></visual></link>"#
        ));
        let d = RobotDescription::from_str_with_base(&t, "m.urdf", Some(&dir)).unwrap();
        assert!(d.bodies[0].visuals.is_empty());
        assert!(d.warnings[0].contains(file), "{:?}", d.warnings);
        // ... a collision mesh is an error.
        let t = robot(&format!(
            r#"<link name="a">{INERTIAL}<collision><geometry><mesh filename="{file}"/></geometry></collision></link>"#
        ));
        match RobotDescription::from_str_with_base(&t, "m.urdf", Some(&dir)).unwrap_err() {
            SimError::Mesh {
                link,
                mesh,
                file: f,
                ..
            } => {
                assert_eq!(
                    (link.as_str(), mesh.as_str(), f.as_str()),
                    ("a", file, "m.urdf")
                )
            }
            e => panic!("{e}"),
        }
    }
}

fn write_binary_cube(path: &Path, header: &[u8]) {
    // A unit cube [0, 1000]^3 (mm) as 12 triangles.
    let v = |x: f32, y: f32, z: f32| [x * 1000.0, y * 1000.0, z * 1000.0];
    let quads = [
        [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)],
        [v(0., 0., 1.), v(1., 0., 1.), v(1., 1., 1.), v(0., 1., 1.)],
        [v(0., 0., 0.), v(1., 0., 0.), v(1., 0., 1.), v(0., 0., 1.)],
        [v(0., 1., 0.), v(1., 1., 0.), v(1., 1., 1.), v(0., 1., 1.)],
        [v(0., 0., 0.), v(0., 1., 0.), v(0., 1., 1.), v(0., 0., 1.)],
        [v(1., 0., 0.), v(1., 1., 0.), v(1., 1., 1.), v(1., 0., 1.)],
    ];
    let mut b = vec![b' '; 80];
    b[..header.len()].copy_from_slice(header);
    b.extend_from_slice(&12u32.to_le_bytes());
    for q in quads {
        for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            b.extend_from_slice(&[0u8; 12]);
            for p in tri {
                for c in p {
                    b.extend_from_slice(&c.to_le_bytes());
                }
            }
            b.extend_from_slice(&[0u8; 2]);
        }
    }
    std::fs::write(path, b).unwrap();
}

#[test]
fn stl_fixtures_ascii_and_binary_load_with_scale() {
    let dir = tmpdir("stl");
    // Binary whose header starts with "solid" (as CAD exporters write).
    write_binary_cube(&dir.join("cube_bin.stl"), b"solid exported by CAD");
    let ascii = "solid tri\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 2000 0 0\n  \
                 vertex 0 1000 500\n endloop\nendfacet\nendsolid tri\n";
    std::fs::write(dir.join("tri_ascii.STL"), ascii).unwrap();
    let urdf = robot(&format!(
        r#"<link name="base">{INERTIAL}
             <collision><geometry><mesh filename="cube_bin.stl" scale="0.001 0.001 0.001"/></geometry></collision>
             <visual><geometry><mesh filename="tri_ascii.STL" scale="0.001 0.002 0.001"/></geometry></visual>
           </link>"#
    ));
    let path = dir.join("robot.urdf");
    std::fs::write(&path, urdf).unwrap();
    let d = RobotDescription::from_file(&path).unwrap();
    let b = &d.bodies[0];
    let Shape::Mesh(cube) = &b.collisions[0].shape else {
        panic!("collision is not a mesh")
    };
    assert!(cube.binary);
    assert_eq!(cube.triangles.len(), 12);
    let (lo, hi) = cube.bounding_box();
    assert_eq!((lo, hi), ([0.0; 3], [1.0; 3]));
    let Shape::Mesh(tri) = &b.visuals[0].shape else {
        panic!("visual is not a mesh")
    };
    assert!(!tri.binary);
    assert_eq!(tri.triangles.len(), 1);
    assert_eq!(tri.bounding_box().1, [2.0, 2.0, 0.5]);
    // The mesh collider (a convex hull) stands on the floor: a 1 kg cube with its corner at the
    // body origin starts with its bottom face at z = 0 and stays there.
    let model = Model::from_description(d, SimOptions::default()).unwrap();
    let mut sim = hsl_sim::Sim::new(model, 0).unwrap();
    sim.step(500).unwrap();
    let z = sim.body_pose(0).translation.z;
    assert!(z.abs() < 2e-3, "cube origin at z = {z} m");
}

#[test]
fn robot_meshes_urdf_loads_out_of_the_box() {
    // The CAD meshes ship in assets/robots/mrl_hsl/meshes: robot_meshes.urdf loads from a fresh clone.
    let urdf =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/robots/mrl_hsl/robot_meshes.urdf");
    let d = RobotDescription::from_file(&urdf).unwrap();
    let mut n = 0;
    for b in &d.bodies {
        for v in &b.visuals {
            if let Shape::Mesh(m) = &v.shape {
                assert!(m.binary);
                n += 1;
            }
        }
    }
    assert_eq!(n, 21, "visual meshes (hip1 is used twice)");
    // Chest.STL is 111 x 182 x 333 mm.
    let chest = &d.bodies[0].visuals[0].shape;
    let Shape::Mesh(m) = chest else { panic!() };
    let (lo, hi) = m.bounding_box();
    assert!(((hi[1] - lo[1]) - 0.182).abs() < 1e-3, "{lo:?} {hi:?}");
    assert_eq!(m.triangles.len(), 51786);
}

#[test]
fn shipped_meshes_are_the_reference_meshes_unchanged() {
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference/meshes");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/robots/mrl_hsl/meshes");
    if !reference.is_dir() {
        println!(
            "SKIPPED: {} does not exist; the byte-for-byte mesh check did not run",
            reference.display()
        );
        return;
    }
    let mut n = 0;
    for e in std::fs::read_dir(&reference).unwrap() {
        let e = e.unwrap();
        let ours = std::fs::read(shipped.join(e.file_name())).unwrap();
        assert!(
            ours == std::fs::read(e.path()).unwrap(),
            "{:?} differs",
            e.file_name()
        );
        n += 1;
    }
    assert_eq!(n, 20);
}

/// The model's IMU and foot boards are the frames its configuration names, whichever constructor
/// built it.
fn assert_sensors_follow_config(model: &Model) {
    let frames = &model.description.frames;
    let sensor = &model.config.sensor;
    let want = frames.get(&sensor.imu.frame);
    match (model.imu, want) {
        (Some(got), Some(want)) => {
            assert_eq!(got.body, want.body, "IMU body");
            assert_eq!(
                got.body_from_frame.translation, want.body_from_frame.translation,
                "IMU offset"
            );
        }
        (None, None) => {}
        (got, want) => panic!(
            "IMU frame `{}`: model has {got:?}, URDF has {want:?}",
            sensor.imu.frame
        ),
    }
    let configured: Vec<&str> = sensor
        .fsr
        .foot
        .iter()
        .filter(|f| frames.contains_key(&f.frame))
        .map(|f| f.name.as_str())
        .collect();
    let attached: Vec<&str> = model.feet.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(attached, configured, "foot boards");
}

#[test]
fn imu_frame_comes_from_the_configuration_in_both_constructors() {
    // The built-in robot with its IMU link renamed, and a configuration that names the new frame.
    let builtin = hsl_sim::model::BUILTIN_URDF;
    for s in [r#"<link name="imu"/>"#, r#"<child link="imu"/>"#] {
        assert_eq!(builtin.matches(s).count(), 1, "{s} in robot.urdf");
    }
    let renamed = builtin
        .replace(r#"<link name="imu"/>"#, r#"<link name="cm730"/>"#)
        .replace(r#"<child link="imu"/>"#, r#"<child link="cm730"/>"#);
    let d = load(&renamed).unwrap();
    let cm730 = d.frames["cm730"];
    assert!(!d.frames.contains_key("imu"));

    // with_config: the configured frame.
    let mut cfg = hsl_sim::RobotConfig::builtin();
    cfg.sensor.imu.frame = "cm730".into();
    let model = Model::with_config(d.clone(), cfg, SimOptions::default()).unwrap();
    let imu = model
        .imu
        .expect("IMU attached to the configured frame `cm730`");
    assert_eq!(imu.body, cm730.body);
    assert_eq!(model.feet.len(), 2);
    assert_sensors_follow_config(&model);
    let mut sim = hsl_sim::Sim::new(model, 0).unwrap();
    sim.step(1).unwrap();
    assert!(sim.imu().is_some(), "no IMU reading from frame `cm730`");

    // with_config, a frame the URDF lacks: a configuration given for this robot must match it
    // (regression: the IMU used to vanish silently).
    let mut cfg = hsl_sim::RobotConfig::builtin();
    cfg.sensor.imu.frame = "no_such_frame".into();
    let e = Model::with_config(d.clone(), cfg, SimOptions::default()).unwrap_err();
    assert!(
        matches!(&e, SimError::ConfigMismatch(m) if m.contains("IMU frame `no_such_frame`")),
        "{e}"
    );

    // from_description: the default configuration's frame (`imu`), absent from the renamed URDF
    // (left out with a warning) ...
    let model = Model::from_description(d, SimOptions::default()).unwrap();
    assert_eq!(model.config.sensor.imu.frame, "imu");
    assert!(model.imu.is_none());
    assert!(
        model.warnings.iter().any(|w| w.contains("IMU frame `imu`")),
        "{:?}",
        model.warnings
    );
    assert_eq!(model.feet.len(), 2);
    assert_sensors_follow_config(&model);
    // ... and present in the original one.
    let d = load(builtin).unwrap();
    let imu_frame = d.frames["imu"];
    let model = Model::from_description(d, SimOptions::default()).unwrap();
    assert_eq!(model.imu.expect("IMU on frame `imu`").body, imu_frame.body);
    assert_sensors_follow_config(&model);
}

// ---- Loader robustness (issue 13): each test guards one reliability defect. ----

fn builtin_description() -> RobotDescription {
    load(hsl_sim::model::BUILTIN_URDF).unwrap()
}

#[test]
fn non_ascii_quotes_never_panic_the_loader() {
    // Regression: the hand-written pre-scan sliced after the first character following `=` and
    // panicked on `type=“revolute”`, even inside an XML comment.
    let with_comment = hsl_sim::model::BUILTIN_URDF.replacen(
        "<robot name=\"mrl_hsl\">",
        "<robot name=\"mrl_hsl\"><!-- <joint name=\"x\" type=“fixed”> -->",
        1,
    );
    assert_eq!(load(&with_comment).unwrap().joints.len(), 20);
    let t = robot(&format!(
        "{}{}{}",
        link("a"),
        link("b"),
        joint("j", "revolute", "a", "b").replace("type=\"revolute\"", "type=“revolute”")
    ));
    match load(&t).unwrap_err() {
        SimError::MalformedUrdf { file, message } => {
            assert_eq!(file, "test.urdf");
            assert!(
                message.contains(" at 3:"),
                "the position is named: {message}"
            );
        }
        e => panic!("{e}"),
    }
}

#[test]
fn bad_joint_numbers_are_blamed_on_their_joint() {
    let base = |j: String| robot(&format!("{}{}{j}", link("a"), link("b")));
    let cases = [
        // Regression: a NaN origin was reported as a divergence of body `chest`.
        (
            joint("j1", "revolute", "a", "b").replace(r#"xyz="0 0 -0.1""#, r#"xyz="0 NaN -0.1""#),
            "joint `j1` <origin>",
        ),
        (
            joint("j1", "revolute", "a", "b").replace(r#"effort="1""#, r#"effort="-3""#),
            "joint `j1` <limit>",
        ),
        (
            joint("j1", "revolute", "a", "b")
                .replace("</joint>", r#"<dynamics damping="nan"/></joint>"#),
            "joint `j1` <dynamics>",
        ),
        (
            joint("j1", "revolute", "a", "b").replace(
                "</joint>",
                r#"<dynamics damping="0.1" friction="-1"/></joint>"#,
            ),
            "joint `j1` <dynamics>",
        ),
        (
            joint("j1", "revolute", "a", "b").replace(r#"velocity="1""#, r#"velocity="inf""#),
            "joint `j1` <limit>",
        ),
    ];
    for (j, element) in cases {
        match load(&base(j)).unwrap_err() {
            SimError::InvalidValue {
                element: e, file, ..
            } => {
                assert!(e.starts_with(element), "{e} (expected {element})");
                assert_eq!(file, "test.urdf");
            }
            e => panic!("{e}"),
        }
    }
    // Two joints of one name.
    let t = robot(&format!(
        "{}{}{}{}{}",
        link("a"),
        link("b"),
        link("c"),
        joint("j", "revolute", "a", "b"),
        joint("j", "revolute", "b", "c")
    ));
    let e = load(&t).unwrap_err().to_string();
    assert!(
        e.contains("joint `j`") && e.contains("already declared"),
        "{e}"
    );
}

/// Writes a binary STL of the given triangles [mm].
fn write_stl(path: &Path, tris: &[[[f32; 3]; 3]]) {
    let mut b = vec![b' '; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for p in t {
            for c in p {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    std::fs::write(path, b).unwrap();
}

#[test]
fn a_degenerate_collision_hull_is_a_typed_error() {
    // Regression: a flat mesh became a 1 mm ball.
    let dir = tmpdir("flat");
    write_stl(
        &dir.join("flat.stl"),
        &[
            [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]],
            [[1., 0., 0.], [1., 1., 0.], [0., 1., 0.]],
        ],
    );
    let t = robot(&format!(
        r#"<link name="a">{INERTIAL}<collision><geometry><mesh filename="flat.stl"/></geometry></collision></link>"#
    ));
    let d = RobotDescription::from_str_with_base(&t, "flat.urdf", Some(&dir)).unwrap();
    match Model::from_description(d, SimOptions::default()).unwrap_err() {
        SimError::Mesh { link, reason, .. } => {
            assert_eq!(link, "a");
            assert!(reason.contains("degenerate"), "{reason}");
        }
        e => panic!("{e}"),
    }
}

/// A chain of `n` links joined by revolute joints, each with a small box collision.
fn chain(n: usize) -> String {
    let mut body = String::new();
    for i in 0..n {
        body += &format!(
            r#"<link name="l{i}">{INERTIAL}<collision><origin xyz="0 0 -0.05"/><geometry><box size="0.02 0.02 0.02"/></geometry></collision></link>"#
        );
        if i > 0 {
            body += &joint(
                &format!("j{i}"),
                "revolute",
                &format!("l{}", i - 1),
                &format!("l{i}"),
            );
        }
    }
    robot(&body)
}

#[test]
fn self_collision_beyond_31_bodies_is_a_typed_error() {
    // Regression: self-collision was switched off silently above 31 bodies.
    let d = load(&chain(32)).unwrap();
    let e = Model::from_description(d.clone(), SimOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            SimError::SelfCollisionLimit {
                bodies: 32,
                limit: 31
            }
        ),
        "{e}"
    );
    let opts = SimOptions {
        self_collision: false,
        ..Default::default()
    };
    Model::from_description(d, opts).unwrap();
    Model::from_description(load(&chain(31)).unwrap(), SimOptions::default()).unwrap();
}

#[test]
fn ids_are_never_clamped_and_a_config_must_cover_every_joint() {
    // Regression: from_description clamped IDs at 253 (254 joints, two with ID 253).
    let d = load(&chain(255)).unwrap();
    let opts = SimOptions {
        self_collision: false,
        ..Default::default()
    };
    let e = Model::from_description(d, opts).unwrap_err();
    assert!(
        matches!(e, SimError::LimitExceeded { limit: 253, .. }),
        "{e}"
    );
    // Regression: a configuration missing a joint gave it ID 253, a NaN stall torque and
    // goal_ticks -1, silently. Now the joint is passive (a torque-off servo's armature and gear
    // friction, no servo, so no goal and no stall torque) and the model says so in a warning.
    let mut cfg = hsl_sim::RobotConfig::builtin();
    cfg.joints.retain(|j| j.name != "l_knee");
    let m = Model::with_config(builtin_description(), cfg, SimOptions::default()).unwrap();
    let k = m.joint_index("l_knee").unwrap();
    assert!(m.joint_params[k].servo.is_none());
    assert!(m.joint_params[k].armature > 0.0);
    assert!(
        m.warnings
            .iter()
            .any(|w| w.contains("`l_knee`") && w.contains("passive")),
        "{:?}",
        m.warnings
    );
    let mut sim = hsl_sim::Sim::new(m.clone(), 0).unwrap();
    assert!(sim.servo_mut(k).is_none());
    // Duplicate names in the configuration.
    let text =
        hsl_sim::config::BUILTIN_ROBOT_TOML.replacen("name = \"r_knee\"", "name = \"l_knee\"", 1);
    let e = hsl_sim::RobotConfig::from_toml_str(&text, "dup.toml").unwrap_err();
    assert!(e.to_string().contains("l_knee"), "{e}");
}

#[test]
fn input_sizes_are_bounded() {
    // /dev/zero as URDF, configuration and mesh: a typed error, not gigabytes.
    let zero = Path::new("/dev/zero");
    let e = RobotDescription::from_file(zero).unwrap_err();
    assert!(matches!(e, SimError::LimitExceeded { .. }), "{e}");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/robots/mrl_hsl/robot.urdf");
    let e = Model::from_urdf(&urdf, Some(zero), SimOptions::default()).unwrap_err();
    assert!(matches!(e, SimError::LimitExceeded { .. }), "{e}");
    let t = robot(&format!(
        r#"<link name="a">{INERTIAL}<collision><geometry><mesh filename="/dev/zero.stl"/></geometry></collision></link>"#
    ));
    let dir = tmpdir("zeromesh");
    let _ = std::fs::remove_file(dir.join("zero.stl"));
    std::os::unix::fs::symlink(zero, dir.join("zero.stl")).unwrap();
    let t = t.replace("/dev/zero.stl", "zero.stl");
    let e = RobotDescription::from_str_with_base(&t, "z.urdf", Some(&dir)).unwrap_err();
    assert!(
        matches!(&e, SimError::Mesh { reason, .. } if reason.contains("too many mesh bytes")),
        "{e}"
    );
    // A 20 000-link URDF fails fast, naming the limit.
    let t0 = std::time::Instant::now();
    let e = load(&chain(20_000)).unwrap_err();
    match e {
        SimError::LimitExceeded {
            what, limit, found, ..
        } => {
            assert_eq!((what, limit, found.as_str()), ("links", 1000, "20000"));
        }
        e => panic!("{e}"),
    }
    println!("20 000 links rejected in {:?}", t0.elapsed());
}

#[test]
fn foot_sides_come_from_the_configuration() {
    // Regression: the side was guessed from the name's first letter.
    let mut cfg = hsl_sim::RobotConfig::builtin();
    for f in &mut cfg.sensor.fsr.foot {
        f.name = format!("foot_{}", f.frame);
    }
    let model =
        Model::with_config(builtin_description(), cfg.clone(), SimOptions::default()).unwrap();
    let mut sim = hsl_sim::Sim::new(model, 0).unwrap();
    sim.step(1).unwrap();
    let left = &sim.model().feet[sim
        .model()
        .feet
        .iter()
        .position(|f| f.side == hsl_sim::Side::Left)
        .unwrap()];
    assert_eq!(left.name, "foot_l_sole");
    // Two feet on one side is a configuration error.
    cfg.sensor.fsr.foot[1].side = cfg.sensor.fsr.foot[0].side;
    let e = cfg.validate().unwrap_err();
    assert!(e.to_string().contains("side"), "{e}");
}

#[test]
fn a_root_pose_below_the_floor_is_refused() {
    // Regression: a robot started with its chest below z = 0 ran and reported "fell yes".
    let opts = SimOptions {
        initial_root_pose: Some(hsl_sim::rapier3d_f64::math::Pose::from_translation(
            hsl_sim::rapier3d_f64::math::Vector::new(0.0, 0.0, -0.2),
        )),
        ..Default::default()
    };
    let e = Model::builtin(opts).unwrap_err();
    assert!(
        matches!(
            e,
            SimError::InvalidParameter {
                name: "initial_root_pose",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn dummy_links_and_package_visuals_of_ros_urdfs_load() {
    // Third-party features, in a URDF of our own: a 1e-9 kg link with zero inertia on a fixed
    // joint (pinocchio and MuJoCo accept it: it merges into its parent), a package:// visual mesh
    // resolved through a package path, and one that cannot be resolved (left out, warned).
    let dir = tmpdir("rospkg");
    let pkg = dir.join("my_bot_description");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    write_binary_cube(&pkg.join("meshes/body.stl"), b"cube");
    let t = robot(&format!(
        r#"{}<link name="dummy"><inertial><mass value="1e-9"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
           <joint name="fix" type="fixed"><parent link="a"/><child link="dummy"/></joint>
           <link name="b">{INERTIAL}<visual><geometry><mesh filename="package://my_bot_description/meshes/body.stl" scale="0.001 0.001 0.001"/></geometry></visual>
             <visual><geometry><mesh filename="package://missing_pkg/meshes/x.dae"/></geometry></visual></link>
           {}"#,
        link("a"),
        joint("j", "revolute", "dummy", "b")
    ));
    let path = pkg.join("urdf/bot.urdf");
    std::fs::write(&path, &t).unwrap();
    // From its checkout: package:// resolves through the URDF's folders.
    let d = RobotDescription::from_file(&path).unwrap();
    assert_eq!(d.bodies.len(), 2);
    assert!((d.bodies[0].mass - (1.0 + 1e-9)).abs() < 1e-15);
    assert_eq!(d.bodies[1].visuals.len(), 1, "the resolvable visual");
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
    assert!(d.warnings[0].contains("missing_pkg"), "{:?}", d.warnings);
    // Elsewhere: through an explicit package path.
    let copy = dir.join("bot.urdf");
    std::fs::write(&copy, &t).unwrap();
    let opts = hsl_sim::LoadOptions {
        package_paths: vec![dir.clone()],
        ros_environment: false,
        ..Default::default()
    };
    let d = RobotDescription::from_file_with(&copy, &opts).unwrap();
    assert_eq!(d.bodies[1].visuals.len(), 1);
    // Strict: an unreadable visual is an error; a collision one always is.
    let strict = hsl_sim::LoadOptions {
        skip_unreadable_visuals: false,
        ..opts.clone()
    };
    let e = RobotDescription::from_file_with(&copy, &strict).unwrap_err();
    assert!(
        matches!(&e, SimError::Mesh { mesh, .. } if mesh.contains("missing_pkg")),
        "{e}"
    );
    let t2 = t
        .replace(
            "<visual><geometry><mesh filename=\"package://missing_pkg",
            "<collision><geometry><mesh filename=\"package://missing_pkg",
        )
        .replace(
            "x.dae\"/></geometry></visual>",
            "x.dae\"/></geometry></collision>",
        );
    std::fs::write(&copy, &t2).unwrap();
    assert!(matches!(
        RobotDescription::from_file_with(&copy, &opts).unwrap_err(),
        SimError::Mesh { .. }
    ));
    // A moving body of zero inertia is still refused, naming it.
    let t3 = robot(&format!(
        r#"{}<link name="b"><inertial><mass value="1e-9"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>{}"#,
        link("a"),
        joint("j", "revolute", "a", "b")
    ));
    assert!(matches!(load(&t3).unwrap_err(), SimError::InvalidInertia { link, .. } if link == "b"));
}

#[test]
fn bodies_overlapping_at_the_zero_pose_stop_colliding_with_a_warning() {
    // Two non-adjacent links whose boxes overlap at q = 0 (the mesh self-collision that made a
    // third-party Darwin-OP vibrate): the pair is excluded and the user told.
    let boxed = |name: &str| {
        format!(
            r#"<link name="{name}">{INERTIAL}<collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>"#
        )
    };
    let t = robot(&format!(
        "{}{}{}{}{}",
        boxed("a"),
        boxed("b"),
        boxed("c"),
        joint("ab", "revolute", "a", "b"),
        joint("bc", "revolute", "b", "c").replace(r#"xyz="0 0 -0.1""#, r#"xyz="0 0 0.05""#)
    ));
    // c sits 0.1 - 0.05 = 0.05 m below a: the 0.1 m boxes overlap.
    let model = Model::from_description(load(&t).unwrap(), SimOptions::default()).unwrap();
    assert!(
        model.exclude_body_pairs.contains(&(0, 2)),
        "{:?}",
        model.exclude_body_pairs
    );
    assert!(
        model
            .warnings
            .iter()
            .any(|w| w.contains("`a` and `c` overlap")),
        "{:?}",
        model.warnings
    );
    // The built-in robot has no such pair.
    let m = Model::builtin(SimOptions::default()).unwrap();
    assert!(
        m.warnings.is_empty(),
        "built-in robot warnings: {:?}",
        m.warnings
    );
}
