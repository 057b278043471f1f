use clap::Parser;

fn main() {
    // Like any Unix filter, stop quietly when the reader of our output goes
    // away (`biphasic laws | head`), instead of panicking on a broken pipe.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Under mpirun, `--help` and usage errors are printed by rank 0 alone.
    let cli = match biphasic::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if biphasic::parallel::launched_rank() > 0 => std::process::exit(e.exit_code()),
        Err(e) => e.exit(),
    };
    let fail = |e: biphasic::error::Error| -> ! {
        // Under mpirun rank 0 prints the error the run ends with; the
        // others' are the same, or were printed where they happened
        // (`parallel::agree`).
        if biphasic::parallel::world().is_root() {
            eprintln!("error: {e}");
        }
        biphasic::parallel::finish();
        std::process::exit(e.exit_code());
    };
    // Join an MPI run before the thread pool: its ranks share the cores.
    let world = biphasic::parallel::init().unwrap_or_else(|e| fail(e));
    let mut pool = rayon::ThreadPoolBuilder::new();
    if world.size > 1 && std::env::var_os("RAYON_NUM_THREADS").is_none() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        pool = pool.num_threads((cores / world.size).max(1));
    }
    let result = match pool.build() {
        Ok(pool) => pool.install(|| biphasic::cli::run(cli)),
        Err(_) => biphasic::cli::run(cli),
    };
    if let Err(e) = result {
        fail(e);
    }
    biphasic::parallel::finish();
}
