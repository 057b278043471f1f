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
    let result = match rayon::ThreadPoolBuilder::new().build() {
        Ok(pool) => pool.install(|| biphasic::cli::run(cli)),
        Err(_) => biphasic::cli::run(cli),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
