//! The worker threads of the subcommands that run cells in parallel (`--jobs`).

use crate::error::CliError;

/// Runs `f` on a rayon pool of `jobs` threads (`None`: one per core) and returns its result
/// with the number of threads. The core's parallel work runs on the current pool, so all of it
/// inside `f` uses this one.
pub fn with_jobs<R: Send>(
    jobs: Option<usize>,
    f: impl FnOnce() -> R + Send,
) -> Result<(R, usize), CliError> {
    let threads =
        jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::Io(format!("--jobs {threads}: {e}")))?;
    Ok((pool.install(f), threads))
}
