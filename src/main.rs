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
    let fail = |e: biphasic::error::Error| -> ! {
        // Under mpirun every rank reports its own error; rank 0's is the run's.
        match biphasic::parallel::world() {
            w if w.size > 1 && !w.is_root() => eprintln!("error (rank {}): {e}", w.rank),
            _ => eprintln!("error: {e}"),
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
