//! `acego-view graph URDF`: the morphology graph of SPEC §8 as a table or JSON.

use std::process::ExitCode;

use acego_core::morphology::{ChainLinks, FEATURE_NAMES, MorphologyGraph};
use anyhow::Context;
use serde::Serialize;

use crate::cli::GraphArgs;

#[derive(Serialize)]
struct NodeJson<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    kind: &'a str,
    parent: &'a str,
    child: &'a str,
}

#[derive(Serialize)]
struct GraphJson<'a> {
    robot: &'a str,
    root_link: &'a str,
    nodes: Vec<NodeJson<'a>>,
    actuated_joints: Vec<&'a str>,
    feature_names: &'a [&'a str],
    features: &'a [[f64; 29]],
    left_chain: Vec<&'a str>,
    right_chain: Vec<&'a str>,
    normalized_adjacency: Vec<Vec<f64>>,
}

/// Joints `--json` writes: its adjacency is dense, so 10,000 joints took 1.6 GB and a minute
/// (real robots have tens).
const MAX_JSON_NODES: usize = 2048;

pub fn run(args: &GraphArgs) -> anyhow::Result<ExitCode> {
    let path = &args.urdf;
    // The loaders' URDF reader: size, depth and finite-number checks before the graph.
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .with_context(|| format!("{}: not a file name", path.display()))?;
    let robot = acego_loaders::robot::parse_urdf(&acego_loaders::bytes_source::LocalSource::new(dir), name)?;
    let chains = ChainLinks {
        base_link: args.base_link.as_deref(),
        left_ee: args.left_ee.as_deref(),
        right_ee: args.right_ee.as_deref(),
    };
    let graph = MorphologyGraph::build(&robot, chains).with_context(|| format!("{}", path.display()))?;
    if args.json {
        let n = graph.nodes.len();
        if n > MAX_JSON_NODES {
            anyhow::bail!(
                "{}: {n} joints: --json writes the dense {n}×{n} adjacency, for at most {MAX_JSON_NODES} joints \
                 (the tables have no such limit)",
                path.display()
            );
        }
        println!("{}", serde_json::to_string(&to_json(&graph))?);
    } else {
        print_tables(&graph);
    }
    Ok(ExitCode::SUCCESS)
}

fn chain_names<'a>(g: &'a MorphologyGraph, chain: &[usize]) -> Vec<&'a str> {
    chain.iter().map(|&i| g.nodes[i].name.as_str()).collect()
}

fn to_json(g: &MorphologyGraph) -> GraphJson<'_> {
    let adjacency = g.normalized_adjacency();
    GraphJson {
        robot: &g.robot,
        root_link: &g.root_link,
        nodes: g
            .nodes
            .iter()
            .map(|n| NodeJson {
                name: &n.name,
                kind: n.kind.name(),
                parent: &n.parent_link,
                child: &n.child_link,
            })
            .collect(),
        actuated_joints: g.actuated_joints().map(|n| n.name.as_str()).collect(),
        feature_names: &FEATURE_NAMES,
        features: &g.features,
        left_chain: chain_names(g, &g.left_chain),
        right_chain: chain_names(g, &g.right_chain),
        normalized_adjacency: adjacency.row_iter().map(|r| r.iter().copied().collect()).collect(),
    }
}

fn print_tables(g: &MorphologyGraph) {
    println!("robot          {}", g.robot);
    println!("root link      {}", g.root_link);
    println!("nodes          {} joints", g.nodes.len());
    println!("actuated       {}", g.actuated_joints().count());
    for (side, chain) in [("left", &g.left_chain), ("right", &g.right_chain)] {
        let names = if chain.is_empty() {
            format!("(none: give --{side}-ee LINK)")
        } else {
            chain_names(g, chain).join(" → ")
        };
        println!("{side:<6} chain   {} joints: {names}", chain.len());
    }
    println!();
    let width = g.nodes.iter().map(|n| n.name.len()).max().unwrap_or(4).max(5);
    print!("{:<width$} {:<10}", "joint", "type");
    // Each feature's column as wide as its name: no heading is cut.
    let widths: Vec<usize> = FEATURE_NAMES.iter().map(|n| n.len().max(8)).collect();
    for (name, w) in FEATURE_NAMES.iter().zip(&widths) {
        print!(" {name:>w$}");
    }
    println!();
    for (node, row) in g.nodes.iter().zip(&g.features) {
        print!("{:<width$} {:<10}", node.name, node.kind.name());
        for (v, w) in row.iter().zip(&widths) {
            print!(" {v:>w$.3}");
        }
        println!();
    }
}
