use anyhow::Result;
use clap::Parser;

use foothold::cli::{Cli, Command};

fn main() -> Result<()> {
    let cli = Cli::parse();
    let url = cli.lcm_url.as_str();
    match cli.command {
        Command::Run(args) => foothold::run::run(url, args),
        Command::Spy(args) => foothold::spy::run(url, args),
        Command::Log(cmd) => foothold::log::run(url, cmd),
        Command::StandIn(args) => foothold::stand_in::run(url, args),
        Command::Plan(args) => foothold::operator::plan(url, args),
        Command::Commit(args) => foothold::operator::commit(url, args),
        Command::Stop(args) => foothold::operator::stop(url, args),
        Command::Push(args) => foothold::operator::push(url, args),
        Command::Plot(args) => foothold::plot::run(args),
    }
}
