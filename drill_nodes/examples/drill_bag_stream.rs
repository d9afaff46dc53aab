//! Test tool: reads every message of a bag through `drill_bag::messages`, the streaming reader
//! behind `drill_bag play`, without publishing them, and prints how many there were and the most
//! it held at once. For measuring the reader's memory on bags larger than memory should hold
//! (`make bench`). `drill_bag_stream BAG`.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let Some(dir) = std::env::args().nth(1).map(PathBuf::from) else {
        eprintln!("usage: drill_bag_stream BAG");
        return ExitCode::from(2);
    };
    match stream(&dir) {
        Ok((n, bytes, peak)) => {
            println!("messages={n} bytes={bytes} peak_buffered={peak}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("drill_bag_stream: {e}");
            ExitCode::FAILURE
        }
    }
}

fn stream(dir: &std::path::Path) -> Result<(u64, u64, usize), drill_bag::BagError> {
    let info = drill_bag::info(dir)?;
    let files: Vec<PathBuf> = info.files.iter().map(|(f, _)| dir.join(f)).collect();
    let mut s = drill_bag::messages(&files, &[])?;
    let (mut n, mut bytes, mut last) = (0u64, 0u64, 0u64);
    for m in s.by_ref() {
        let m = m?;
        if m.log_ns < last {
            return Err(drill_bag::BagError(format!(
                "message {n} is out of log-time order ({} < {last})",
                m.log_ns
            )));
        }
        last = m.log_ns;
        n += 1;
        bytes += m.data.len() as u64;
    }
    Ok((n, bytes, s.peak_buffered()))
}
