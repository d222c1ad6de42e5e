//! `scenario list` | `scenario dump NAME` | `scenario check FILE`: list the
//! embedded scenarios, write one as an editable TOML file, or check a file
//! (errors name the field and the line).

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["list"] | ["--list"] => {
            for (name, what) in scenario::embedded::EMBEDDED {
                println!("{name:16} {what}");
            }
            ExitCode::SUCCESS
        }
        ["dump", name] => match scenario::load(name).and_then(|s| scenario::to_toml_string(&s)) {
            Ok(text) => {
                print!("{text}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("scenario: {e}");
                ExitCode::FAILURE
            }
        },
        ["check", path] => match scenario::from_file(std::path::Path::new(path)) {
            Ok(s) => {
                println!(
                    "{path}: scenario `{}` with {} terrain objects is valid",
                    s.name,
                    s.terrain.len()
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("{e}");
                ExitCode::FAILURE
            }
        },
        _ => {
            eprintln!("usage: scenario list | scenario dump NAME | scenario check FILE");
            ExitCode::from(2)
        }
    }
}
