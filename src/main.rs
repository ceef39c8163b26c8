//! The `radcache` binary: parse the command line, run, print errors as one line.

use clap::Parser;

fn main() {
    let cli = radcache::cli::Cli::parse();
    if let Err(e) = radcache::commands::run(cli) {
        let mut message = format!("error: {e}");
        let mut source = std::error::Error::source(&e);
        while let Some(s) = source {
            let text = s.to_string();
            if !message.contains(&text) {
                message.push_str(&format!(": {text}"));
            }
            source = s.source();
        }
        eprintln!("{message}");
        std::process::exit(1);
    }
}
