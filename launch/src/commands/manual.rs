//! `flock completions SHELL` and `flock man`: shell completions and manual pages generated
//! from the command-line definitions, so they never disagree with `--help`.

use crate::cli::{Cli, CompletionsArgs, ManArgs};
use anyhow::Context;
use clap::CommandFactory;

/// Prints the completion script of `args.shell` on stdout.
pub fn completions(args: CompletionsArgs) -> anyhow::Result<()> {
    let mut command = Cli::command();
    clap_complete::generate(args.shell, &mut command, "flock", &mut std::io::stdout());
    Ok(())
}

/// Prints the manual page of `flock` on stdout, or writes one page per command into `--out`.
pub fn man(args: ManArgs) -> anyhow::Result<()> {
    let command = Cli::command();
    match args.out {
        None => clap_mangen::Man::new(command).render(&mut std::io::stdout()).context("writing the manual page"),
        Some(dir) => {
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            clap_mangen::generate_to(command, &dir)
                .with_context(|| format!("writing manual pages into {}", dir.display()))?;
            println!("manual pages written into {} (view one with `man -l {}/flock.1`)", dir.display(), dir.display());
            Ok(())
        }
    }
}
