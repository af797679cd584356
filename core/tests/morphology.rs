mod common;

use std::collections::HashMap;

use acego_core::morphology::*;
use common::assert_close;

fn shared_urdf(rel: &str) -> Option<(String, urdf_rs::Robot)> {
    let path = acego_testkit::shared(&format!("data/urdf/{rel}"))?;
    let text = std::fs::read_to_string(&path).expect("shared URDF reads");
    let robot = urdf_rs::read_from_string(&text).expect("shared URDF parses");
    Some((text, robot))
}

/// Joints declared in the file, counted from the text (transmissions also use `<joint name=`
/// but carry no `type`).
fn joint_count_in_text(text: &str) -> usize {
    text.match_indices("<joint name=")
        .filter(|(i, _)| text[*i..].split('>').next().unwrap().contains("type="))
        .count()
}

#[test]
fn shared_robots_have_a_node_per_joint_and_the_right_chains() {
    let cases = [
        ("kuka_iiwa_pybullet/kuka_iiwa/model.urdf", None, Some("lbr_iiwa_link_7"), 7, 0, 7),
        (
            "so100/example-robot-data/robots/so_arm_description/urdf/so100.urdf",
            Some("jaw"),
            Some("gripper"),
            6,
            6,
            5,
        ),
        (
            "tiago_dual/example-robot-data/robots/tiago_description/robots/tiago_dual.urdf",
            Some("arm_left_7_link"),
            Some("arm_right_7_link"),
            129,
            10,
            10,
        ),
        (
            "simple_humanoid_ascii_stl/example-robot-data/robots/simple_humanoid_description/urdf/simple_humanoid.urdf",
            Some("l_wrist"),
            Some("r_wrist"),
            30,
            11,
            11,
        ),
    ];
    for (rel, left, right, joints, left_len, right_len) in cases {
        let Some((text, robot)) = shared_urdf(rel) else { return };
        let chains = ChainLinks { base_link: None, left_ee: left, right_ee: right };
        let g = MorphologyGraph::build(&robot, chains).unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert_eq!(g.nodes.len(), joints, "{rel}: node count");
        assert_eq!(joint_count_in_text(&text), joints, "{rel}: joints in the file");
        assert_eq!(g.left_chain.len(), left_len, "{rel}: left chain");
        assert_eq!(g.right_chain.len(), right_len, "{rel}: right chain");
        assert_eq!(g.features.len(), joints);
        if let Some(ee) = right {
            let last = &g.nodes[*g.right_chain.last().unwrap()];
            assert_eq!(last.child_link, ee, "{rel}: chain ends at the EE");
            let first = &g.nodes[g.right_chain[0]];
            assert_eq!(first.parent_link, g.root_link, "{rel}: chain starts at the base");
            let ee_row = &g.features[*g.right_chain.last().unwrap()];
            assert_eq!(ee_row[25], 0.0, "distance of the EE joint to itself");
            assert_eq!(ee_row[27], 1.0);
        }
        let a = g.normalized_adjacency();
        for i in 0..joints {
            assert_close(a.row(i).sum(), 1.0, 1e-12, "rows of D⁻¹(A + I) sum to 1");
            assert!(a[(i, i)] > 0.0);
        }
    }
}

#[test]
#[allow(clippy::approx_constant)] // the URDF's own truncated literals
fn kuka_features_and_forward_kinematics() {
    let Some((_, robot)) = shared_urdf("kuka_iiwa_pybullet/kuka_iiwa/model.urdf") else { return };
    let g = MorphologyGraph::build(
        &robot,
        ChainLinks { right_ee: Some("lbr_iiwa_link_7"), ..Default::default() },
    )
    .unwrap();
    assert_eq!(FEATURE_NAMES.len(), 29);
    let j2 = &g.features[1];
    assert_eq!(&j2[0..4], &[1.0, 0.0, 0.0, 0.0], "revolute one-hot");
    assert_eq!(&j2[4..7], &[0.0, 0.0, 1.0], "axis");
    assert_eq!(&j2[7..10], &[0.0, 0.0, 0.2025], "origin xyz");
    assert_close(j2[10], (1.57079632679f64).sin(), 1e-12, "sin roll");
    assert_close(j2[15], (3.14159265359f64).cos(), 1e-12, "cos yaw");
    assert_close(j2[16], -2.09439510239, 1e-12, "lower");
    assert_eq!((j2[18], j2[19]), (1.0, 1.0), "has_limit, is_actuated");
    assert_eq!((j2[20], j2[21], j2[22], j2[23]), (1.0, 2.0, 1.0, 1.0), "depth, degree, parents, children");
    assert_eq!((j2[24], j2[25]), (-1.0, 5.0), "no left EE; 5 hops to joint 7");
    assert_eq!(&j2[26..29], &[0.0, 1.0, 1.0]);

    // Zero pose: the arm stands straight up; link 7 sits at the summed joint offsets.
    let zero = g.forward_kinematics(&HashMap::new());
    let p7 = zero["lbr_iiwa_link_7"].translation.vector;
    let height = 0.1575 + 0.2025 + 0.2045 + 0.2155 + 0.1845 + 0.2155 + 0.081;
    assert!((p7 - nalgebra::Vector3::new(0.0, 0.0, height)).norm() < 1e-9, "{p7}");
    // Joint 2 at +90°: joint 2's axis is base +y (Rz(π)·Rx(π/2)·z), so everything above the
    // shoulder (z = 0.36) tips over to +x.
    let bent =
        g.forward_kinematics(&HashMap::from([("lbr_iiwa_joint_2".to_owned(), std::f64::consts::FRAC_PI_2)]));
    let p7 = bent["lbr_iiwa_link_7"].translation.vector;
    assert!((p7 - nalgebra::Vector3::new(height - 0.36, 0.0, 0.36)).norm() < 1e-9, "{p7}");
    let p4 = bent["lbr_iiwa_link_4"].translation.vector;
    assert!((p4 - nalgebra::Vector3::new(0.2045 + 0.2155, 0.0, 0.36)).norm() < 1e-9, "{p4}");
    // Out-of-range values are clamped to the limit (±2.094 rad).
    let over = g.forward_kinematics(&HashMap::from([("lbr_iiwa_joint_2".to_owned(), 3.0)]));
    let at_limit = g.forward_kinematics(&HashMap::from([("lbr_iiwa_joint_2".to_owned(), 2.09439510239)]));
    assert!(
        (over["lbr_iiwa_link_7"].translation.vector - at_limit["lbr_iiwa_link_7"].translation.vector).norm()
            < 1e-12
    );
}

const TWO_LINK: &str = r#"<robot name="two">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="prismatic"><parent link="base"/><child link="a"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/><axis xyz="0 0 1"/></joint>
</robot>"#;

#[test]
fn prismatic_continuous_and_bad_trees() {
    let robot = urdf_rs::read_from_string(TWO_LINK).unwrap();
    let g = MorphologyGraph::build(&robot, ChainLinks { left_ee: Some("b"), ..Default::default() }).unwrap();
    let poses = g.forward_kinematics(&HashMap::from([("j1".to_owned(), 0.9), ("j2".to_owned(), 7.0)]));
    assert!(
        (poses["b"].translation.vector - nalgebra::Vector3::new(0.5, 0.0, 1.0)).norm() < 1e-12,
        "clamped to 0.5"
    );
    assert_eq!(g.features[1][2], 1.0, "continuous one-hot");
    assert_eq!(g.features[1][18], 0.0, "continuous has no limit");
    let missing = TWO_LINK.replace(r#"<parent link="a"/>"#, r#"<parent link="ghost"/>"#);
    let err = MorphologyGraph::build(&urdf_rs::read_from_string(&missing).unwrap(), ChainLinks::default())
        .unwrap_err();
    assert_eq!(err, MorphologyError::MissingParentLink { joint: "j2".into(), link: "ghost".into() });
    assert!(err.to_string().contains("ghost"));
    let unknown = MorphologyGraph::build(&robot, ChainLinks { right_ee: Some("hand"), ..Default::default() });
    assert!(matches!(unknown, Err(MorphologyError::UnknownLink { .. })));
}

/// A non-finite origin must not hang forward kinematics (nalgebra's iterative rotation
/// extraction never converges on a NaN); the pose is simply not finite.
#[test]
fn non_finite_origins_end_in_non_finite_poses() {
    let text = r#"<robot name="r"><link name="a"/><link name="b"/>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0 0 1" rpy="nan 0 inf"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let robot = urdf_rs::read_from_string(text).unwrap();
    let g = MorphologyGraph::build(&robot, ChainLinks::default()).unwrap();
    let pose = g.forward_kinematics(&HashMap::from([("j".to_owned(), 0.5)]));
    assert!(!pose["b"].rotation.coords.iter().all(|v| v.is_finite()), "{:?}", pose["b"]);
}
