//! `texmap`: warp images with the survey's filters, and compare the filters.
//!
//! The CLI only parses, converts and reports; every algorithm lives in the `texmap` crate.
//! Errors print one line, `texmap: error: ...`, naming the argument and the reason, and exit
//! with status 2 having written nothing.

mod compare;
mod parse;
mod reference;
mod warp;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Alias-free texture mapping and image warping (Heckbert's survey of texture mapping).
#[derive(Debug, Parser)]
#[command(name = "texmap", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Warp an image by a perspective map (a quad or an OpenCV-style homography).
    Warp(Box<warp::Args>),
    /// Render the survey's figure-5 scene with every filter: a labelled sheet and a table.
    Compare(compare::Args),
    /// The ground truth of a scene: each pixel's exact pre-image averaged over the texture.
    Reference(reference::Args),
    /// List the filters, one line each.
    Filters,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) if !err.use_stderr() => {
            // --help and --version: print as clap formats them.
            let _ = err.print();
            return ExitCode::SUCCESS;
        }
        Err(err) if err.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // Bare `texmap`: the help, on stderr, as a usage error.
            let _ = err.print();
            return ExitCode::from(2);
        }
        Err(err) => {
            // clap's first paragraph names the argument and the reason; usage hints follow.
            let text = err.render().to_string();
            let message: Vec<&str> = text.lines().map(str::trim).take_while(|l| !l.is_empty()).collect();
            eprintln!("texmap: {}", message.join(" "));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Warp(args) => warp::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Reference(args) => reference::run(&args),
        Command::Filters => {
            for &kind in texmap::filter::REGISTRY {
                let default = if kind == texmap::filter::FilterKind::default() { " (default)" } else { "" };
                println!("{:<14} {}{default}", kind.name(), kind.summary());
                let keys = texmap::filter::FilterOptions::keys(kind);
                if !keys.is_empty() {
                    println!("{:<14} options: {}", "", keys.join(", "));
                }
            }
            println!("{:<14} any order n in 1..=4 of repeated integration", "repeated-n");
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // One line: the context chain joined, no backtrace.
            let msg = err.chain().map(|e| e.to_string()).collect::<Vec<_>>().join(": ");
            eprintln!("texmap: error: {}", msg.replace('\n', " "));
            ExitCode::from(2)
        }
    }
}
