use clap::Parser;

fn main() {
    // Like any Unix filter, stop quietly when the reader of our output goes
    // away (`biphasic laws | head`), instead of panicking on a broken pipe.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = biphasic::cli::Cli::parse();
    if let Err(e) = biphasic::cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
