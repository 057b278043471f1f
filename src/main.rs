use clap::Parser;

fn main() {
    let cli = biphasic::cli::Cli::parse();
    if let Err(e) = biphasic::cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
