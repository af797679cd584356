//! The joint-centric kinematic graph of a robot (paper appendix "Robot Kinematic Graph
//! Construction", SPEC §8): one node per URDF joint, edges parent → child, the 29 node
//! features, Ā = D⁻¹(A + I), left/right manipulation chains, and forward kinematics.

use std::collections::{HashMap, VecDeque};

use nalgebra::{DMatrix, Isometry3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::rotation::EulerConvention;

/// Names of the 29 node features, in SPEC §8 order.
pub const FEATURE_NAMES: [&str; 29] = [
    "type_revolute",
    "type_prismatic",
    "type_continuous",
    "type_fixed",
    "axis_x",
    "axis_y",
    "axis_z",
    "origin_x",
    "origin_y",
    "origin_z",
    "sin_roll",
    "sin_pitch",
    "sin_yaw",
    "cos_roll",
    "cos_pitch",
    "cos_yaw",
    "limit_lower",
    "limit_upper",
    "has_limit",
    "is_actuated",
    "depth",
    "degree",
    "parent_count",
    "child_count",
    "dist_left_ee",
    "dist_right_ee",
    "on_left_chain",
    "on_right_chain",
    "on_either_chain",
];
pub const FEATURE_DIM: usize = FEATURE_NAMES.len();

/// A malformed kinematic tree or an end-effector that is not in it.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MorphologyError {
    #[error("joint `{joint}`: parent link `{link}` is not a link of the robot")]
    MissingParentLink { joint: String, link: String },
    #[error("joint `{joint}`: child link `{link}` is not a link of the robot")]
    MissingChildLink { joint: String, link: String },
    #[error("link `{link}` is the child of two joints (`{first}` and `{second}`)")]
    TwoParents { link: String, first: String, second: String },
    #[error("the robot has no root link (every link has a parent joint: a cycle)")]
    NoRoot,
    #[error("the robot has several root links ({0}); a URDF is one tree")]
    SeveralRoots(String),
    #[error("{role} link `{link}` is not a link of the robot")]
    UnknownLink { role: &'static str, link: String },
    #[error("end-effector link `{ee}` is not below base link `{base}`")]
    NotBelowBase { ee: String, base: String },
}

/// URDF joint types; only the first four have a one-hot feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
    Continuous,
    Fixed,
    Floating,
    Planar,
    Spherical,
}

impl JointKind {
    fn from_urdf(t: &urdf_rs::JointType) -> Self {
        match t {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            urdf_rs::JointType::Floating => JointKind::Floating,
            urdf_rs::JointType::Planar => JointKind::Planar,
            urdf_rs::JointType::Spherical => JointKind::Spherical,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::Continuous => "continuous",
            JointKind::Fixed => "fixed",
            JointKind::Floating => "floating",
            JointKind::Planar => "planar",
            JointKind::Spherical => "spherical",
        }
    }
}

/// One joint of the graph with what FK and the features need.
#[derive(Debug, Clone, PartialEq)]
pub struct JointNode {
    pub name: String,
    pub kind: JointKind,
    pub parent_link: String,
    pub child_link: String,
    /// Unit motion axis in the joint frame.
    pub axis: Vector3<f64>,
    pub origin_xyz: [f64; 3],
    pub origin_rpy: [f64; 3],
    /// Position limits; meaningful only when `has_limit`.
    pub lower: f64,
    pub upper: f64,
    pub has_limit: bool,
    /// `(joint, multiplier, offset)` when this joint mimics another.
    pub mimic: Option<(String, f64, f64)>,
}

impl JointNode {
    pub fn is_actuated(&self) -> bool {
        !matches!(self.kind, JointKind::Fixed) && self.mimic.is_none()
    }

    /// Transform from the parent link frame to the child link frame at joint value `q`
    /// (clamped to the limits where the joint has them).
    pub fn transform(&self, q: f64) -> Isometry3<f64> {
        let q = if self.has_limit { q.clamp(self.lower, self.upper) } else { q };
        let r = EulerConvention::default().to_matrix(self.origin_rpy);
        let origin = Isometry3::from_parts(
            Translation3::from(Vector3::from(self.origin_xyz)),
            // Closed form: `from_matrix` iterates to convergence, forever on a NaN.
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
        );
        let axis = Unit::new_normalize(self.axis);
        let motion = match self.kind {
            JointKind::Revolute | JointKind::Continuous => {
                Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_axis_angle(&axis, q))
            }
            JointKind::Prismatic => Isometry3::translation(axis.x * q, axis.y * q, axis.z * q),
            _ => Isometry3::identity(),
        };
        origin * motion
    }
}

/// Which links the chains run between.
#[derive(Debug, Clone, Copy, Default)]
pub struct ChainLinks<'a> {
    /// Where the chains start; the root link when `None`.
    pub base_link: Option<&'a str>,
    pub left_ee: Option<&'a str>,
    pub right_ee: Option<&'a str>,
}

/// The cached graph payload: nodes, features, adjacency and chain masks.
#[derive(Debug, Clone, PartialEq)]
pub struct MorphologyGraph {
    pub robot: String,
    pub root_link: String,
    pub links: Vec<String>,
    pub nodes: Vec<JointNode>,
    /// Parent joint of each joint (the joint whose child link is this joint's parent link).
    pub parent: Vec<Option<usize>>,
    pub children: Vec<Vec<usize>>,
    /// Joints from the base to the left end-effector, in that order.
    pub left_chain: Vec<usize>,
    pub right_chain: Vec<usize>,
    /// One row of [`FEATURE_NAMES`] per node.
    pub features: Vec<[f64; FEATURE_DIM]>,
    /// Joints in an order where every parent comes before its children.
    topological: Vec<usize>,
}

impl MorphologyGraph {
    /// Build the graph of a parsed URDF and the chains to the given end-effector links.
    pub fn build(robot: &urdf_rs::Robot, chains: ChainLinks<'_>) -> Result<Self, MorphologyError> {
        let links: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
        let nodes: Vec<JointNode> = robot.joints.iter().map(node_of).collect();
        let mut joint_of_child: HashMap<&str, usize> = HashMap::new();
        for (i, n) in nodes.iter().enumerate() {
            if !links.contains(&n.parent_link) {
                return Err(MorphologyError::MissingParentLink {
                    joint: n.name.clone(),
                    link: n.parent_link.clone(),
                });
            }
            if !links.contains(&n.child_link) {
                return Err(MorphologyError::MissingChildLink {
                    joint: n.name.clone(),
                    link: n.child_link.clone(),
                });
            }
            if let Some(&first) = joint_of_child.get(n.child_link.as_str()) {
                return Err(MorphologyError::TwoParents {
                    link: n.child_link.clone(),
                    first: nodes[first].name.clone(),
                    second: n.name.clone(),
                });
            }
            joint_of_child.insert(&n.child_link, i);
        }
        let roots: Vec<&String> = links.iter().filter(|l| !joint_of_child.contains_key(l.as_str())).collect();
        let root_link = match roots.as_slice() {
            [] => return Err(MorphologyError::NoRoot),
            [root] => (*root).clone(),
            many => {
                let names: Vec<&str> = many.iter().map(|s| s.as_str()).collect();
                return Err(MorphologyError::SeveralRoots(names.join(", ")));
            }
        };
        let parent: Vec<Option<usize>> =
            nodes.iter().map(|n| joint_of_child.get(n.parent_link.as_str()).copied()).collect();
        let mut children = vec![Vec::new(); nodes.len()];
        for (i, p) in parent.iter().enumerate() {
            if let Some(p) = p {
                children[*p].push(i);
            }
        }
        let topological = topological_order(&parent, &children);
        if topological.len() != nodes.len() {
            return Err(MorphologyError::NoRoot);
        }
        let base = chains.base_link.unwrap_or(&root_link);
        if !links.iter().any(|l| l == base) {
            return Err(MorphologyError::UnknownLink { role: "base", link: base.to_owned() });
        }
        let chain = |ee: Option<&str>, role| match ee {
            None => Ok(Vec::new()),
            Some(ee) => chain_between(&nodes, &joint_of_child, &links, base, ee, role),
        };
        let left_chain = chain(chains.left_ee, "left end-effector")?;
        let right_chain = chain(chains.right_ee, "right end-effector")?;
        let mut graph = Self {
            robot: robot.name.clone(),
            root_link,
            links,
            nodes,
            parent,
            children,
            left_chain,
            right_chain,
            features: Vec::new(),
            topological,
        };
        graph.features = graph.compute_features();
        Ok(graph)
    }

    /// Neighbours of a joint in the undirected joint graph.
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.parent[i].into_iter().chain(self.children[i].iter().copied())
    }

    /// Hop distance from every joint to `target` (all reachable: the graph is a tree).
    fn distances_to(&self, target: usize) -> Vec<usize> {
        let mut dist = vec![usize::MAX; self.nodes.len()];
        let mut queue = VecDeque::from([target]);
        dist[target] = 0;
        while let Some(i) = queue.pop_front() {
            for n in self.neighbours(i) {
                if dist[n] == usize::MAX {
                    dist[n] = dist[i] + 1;
                    queue.push_back(n);
                }
            }
        }
        dist
    }

    fn compute_features(&self) -> Vec<[f64; FEATURE_DIM]> {
        let n = self.nodes.len();
        let mut depth = vec![0usize; n];
        for &i in &self.topological {
            depth[i] = self.parent[i].map_or(0, |p| depth[p] + 1);
        }
        let dist = |chain: &[usize]| chain.last().map(|&ee| self.distances_to(ee));
        let (dist_left, dist_right) = (dist(&self.left_chain), dist(&self.right_chain));
        let hops = |d: &Option<Vec<usize>>, i: usize| d.as_ref().map_or(-1.0, |d| d[i] as f64);
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        (0..n)
            .map(|i| {
                let j = &self.nodes[i];
                let (on_l, on_r) = (self.left_chain.contains(&i), self.right_chain.contains(&i));
                let parents = flag(self.parent[i].is_some());
                let kids = self.children[i].len() as f64;
                let [r, p, y] = j.origin_rpy;
                let (lower, upper) = if j.has_limit { (j.lower, j.upper) } else { (0.0, 0.0) };
                [
                    flag(j.kind == JointKind::Revolute),
                    flag(j.kind == JointKind::Prismatic),
                    flag(j.kind == JointKind::Continuous),
                    flag(j.kind == JointKind::Fixed),
                    j.axis.x,
                    j.axis.y,
                    j.axis.z,
                    j.origin_xyz[0],
                    j.origin_xyz[1],
                    j.origin_xyz[2],
                    r.sin(),
                    p.sin(),
                    y.sin(),
                    r.cos(),
                    p.cos(),
                    y.cos(),
                    lower,
                    upper,
                    flag(j.has_limit),
                    flag(j.is_actuated()),
                    depth[i] as f64,
                    parents + kids,
                    parents,
                    kids,
                    hops(&dist_left, i),
                    hops(&dist_right, i),
                    flag(on_l),
                    flag(on_r),
                    flag(on_l || on_r),
                ]
            })
            .collect()
    }

    /// Ā = D⁻¹(A + I), with A the symmetric joint adjacency and D the row sums of A + I.
    pub fn normalized_adjacency(&self) -> DMatrix<f64> {
        let n = self.nodes.len();
        let mut a = DMatrix::<f64>::identity(n, n);
        for i in 0..n {
            for j in self.neighbours(i) {
                a[(i, j)] = 1.0;
            }
        }
        for mut row in a.row_iter_mut() {
            let d: f64 = row.sum();
            row /= d;
        }
        a
    }

    /// Mask over nodes: 1 where the joint is on the chain.
    pub fn chain_mask(chain: &[usize], nodes: usize) -> Vec<bool> {
        (0..nodes).map(|i| chain.contains(&i)).collect()
    }

    /// Actuated joints (not fixed, not mimic), in URDF order.
    pub fn actuated_joints(&self) -> impl Iterator<Item = &JointNode> {
        self.nodes.iter().filter(|n| n.is_actuated())
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// Pose of every link in the root-link frame for the given joint values (radians or
    /// metres; missing joints at 0, mimic joints follow their leader, values clamped to limits).
    pub fn forward_kinematics(&self, values: &HashMap<String, f64>) -> HashMap<String, Isometry3<f64>> {
        let value = |j: &JointNode| match (values.get(&j.name), &j.mimic) {
            (Some(v), _) => *v,
            (None, Some((leader, m, o))) => values.get(leader).copied().unwrap_or(0.0) * m + o,
            (None, None) => 0.0,
        };
        let mut poses = HashMap::with_capacity(self.links.len());
        poses.insert(self.root_link.clone(), Isometry3::identity());
        for &i in &self.topological {
            let j = &self.nodes[i];
            let parent = poses.get(&j.parent_link).copied().unwrap_or_else(Isometry3::identity);
            poses.insert(j.child_link.clone(), parent * j.transform(value(j)));
        }
        poses
    }
}

fn node_of(j: &urdf_rs::Joint) -> JointNode {
    let kind = JointKind::from_urdf(&j.joint_type);
    let axis = Vector3::from(j.axis.xyz.0).try_normalize(1e-12).unwrap_or_else(Vector3::x);
    let (lower, upper) = (j.limit.lower, j.limit.upper);
    let has_limit = matches!(kind, JointKind::Revolute | JointKind::Prismatic)
        && lower.is_finite()
        && upper.is_finite()
        && lower < upper;
    JointNode {
        name: j.name.clone(),
        kind,
        parent_link: j.parent.link.clone(),
        child_link: j.child.link.clone(),
        axis,
        origin_xyz: j.origin.xyz.0,
        origin_rpy: j.origin.rpy.0,
        lower,
        upper,
        has_limit,
        mimic: j
            .mimic
            .as_ref()
            .map(|m| (m.joint.clone(), m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0))),
    }
}

fn topological_order(parent: &[Option<usize>], children: &[Vec<usize>]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..parent.len()).filter(|&i| parent[i].is_none()).collect();
    let mut k = 0;
    while k < order.len() {
        order.extend(children[order[k]].iter().copied());
        k += 1;
    }
    order
}

/// Joints from `base` down to `ee`, base first.
fn chain_between(
    nodes: &[JointNode],
    joint_of_child: &HashMap<&str, usize>,
    links: &[String],
    base: &str,
    ee: &str,
    role: &'static str,
) -> Result<Vec<usize>, MorphologyError> {
    if !links.iter().any(|l| l == ee) {
        return Err(MorphologyError::UnknownLink { role, link: ee.to_owned() });
    }
    let mut chain = Vec::new();
    let mut link = ee;
    while link != base {
        let Some(&j) = joint_of_child.get(link) else {
            return Err(MorphologyError::NotBelowBase { ee: ee.to_owned(), base: base.to_owned() });
        };
        chain.push(j);
        link = &nodes[j].parent_link;
    }
    chain.reverse();
    Ok(chain)
}
