//! `acego-view demo --out DIR`: the built-in demo mixture on disk.

use std::process::ExitCode;

use acego_loaders::demo;
use acego_loaders::output::write_tree_atomic;

use crate::cli::DemoArgs;

pub fn run(args: &DemoArgs) -> anyhow::Result<ExitCode> {
    if args.alignment {
        let files =
            demo::alignment::build().map_err(|e| anyhow::anyhow!("building the alignment demo: {e}"))?;
        write_tree_atomic(&args.out, &files)?;
        println!(
            "wrote {} ({} sources, one calibration mistake each but `correct`): try `acego-view doctor projection {} --all`",
            args.out.display(),
            demo::alignment::CASES.len(),
            args.out.join("mixture.toml").display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let built = demo::build().map_err(|e| anyhow::anyhow!("building the demo: {e}"))?;
    write_tree_atomic(&args.out, &built.files)?;
    let flagged = built.episodes.iter().filter(|e| e.expected_rule.is_some()).count();
    println!(
        "wrote {} ({} episodes, {flagged} with an injected defect): open it with `acego-view {}`",
        args.out.display(),
        built.episodes.len(),
        args.out.join("mixture.toml").display()
    );
    Ok(ExitCode::SUCCESS)
}
