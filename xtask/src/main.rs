//! Workspace tasks, run as `cargo xtask <task>` (alias in `.cargo/config.toml`).

use std::process::ExitCode;

const HELP: &str = "\
cargo xtask <task>

Tasks:
  reproduce-paper [--quick] [--out DIR] [--check]
      Run the scenarios of configs/paper/, draw the figures and write the
      reproduction report (default DIR: docs/reproduction/).
  help
      Print this help.
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("help" | "-h" | "--help") => {
            print!("{HELP}");
            ExitCode::SUCCESS
        }
        Some("reproduce-paper") => {
            eprintln!(
                "reproduce-paper is not there yet: it needs the filter, strapdown and \
                 experiment crates (issues #3-#5). Nothing was run."
            );
            ExitCode::FAILURE
        }
        Some(other) => {
            eprintln!("unknown task `{other}`\n\n{HELP}");
            ExitCode::from(2)
        }
    }
}
