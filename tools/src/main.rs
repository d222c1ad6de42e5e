use anyhow::Result;
use clap::Parser;

use foothold::cli::{Cli, Command};

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run(args) => foothold::run::run(&cli.lcm_url, args),
        other => anyhow::bail!("{other:?}: not available yet in this build"),
    }
}
