use clap::Parser;

fn main() -> std::process::ExitCode {
    causeway::cli::init_tracing();
    let cli = causeway::cli::Cli::parse();
    match causeway::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            // `{:#}` prints the whole context chain on one line: "validate bench: clips/x/clip.json: ...".
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
