//! `drill_bag info`'s text: the layout of Jazzy's `ros2 bag info`, times in UTC (ros2 prints
//! local time; these machines run on UTC, and a bag's reader may be anywhere).

use super::reader::BagInfo;
use std::fmt::Write;

const INDENT: &str = "                   ";

pub fn info_text(b: &BagInfo) -> String {
    let mut s = String::new();
    let files: Vec<&str> = b.files.iter().map(|(f, _)| f.as_str()).collect();
    let size: u64 = b.files.iter().map(|(_, n)| n).sum();
    let _ = writeln!(
        s,
        "Files:             {}",
        files.join(&format!("\n{INDENT}"))
    );
    let _ = writeln!(s, "Bag size:          {}", human_size(size));
    let _ = writeln!(s, "Storage id:        {}", b.storage_id);
    let _ = writeln!(s, "ROS Distro:        {}", b.ros_distro);
    let _ = writeln!(s, "Duration:          {}s", seconds(b.duration_ns));
    let _ = writeln!(s, "Start:             {}", date(b.start_ns));
    let _ = writeln!(s, "End:               {}", date(b.start_ns + b.duration_ns));
    let _ = writeln!(s, "Messages:          {}", b.message_count);
    let topics: Vec<String> = b
        .topics
        .iter()
        .map(|t| {
            format!(
                "Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
                t.name, t.type_name, t.count, t.serialization_format
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "Topic information: {}",
        topics.join(&format!("\n{INDENT}"))
    );
    let _ = writeln!(s, "Service:           0");
    let _ = writeln!(s, "Service information: ");
    if let Some(note) = &b.recovered {
        let _ = writeln!(s, "Note:              {note}");
    }
    s
}

fn seconds(ns: u64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

fn human_size(n: u64) -> String {
    const UNITS: [&str; 4] = ["B", "KiB", "MiB", "GiB"];
    let mut v = n as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{n} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// `Dec 15 2026 00:10:19.123456789 (1765757419.123456789)`, UTC.
fn date(ns: u64) -> String {
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    let secs = ns / 1_000_000_000;
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    let t = secs % 86_400;
    format!(
        "{} {d:02} {y} {:02}:{:02}:{:02}.{:09} ({})",
        MONTHS[(m - 1) as usize],
        t / 3600,
        t / 60 % 60,
        t % 60,
        ns % 1_000_000_000,
        seconds(ns)
    )
}

/// Days since 1970-01-01 to (year, month, day): H. Hinnant's algorithm, to spare a date crate.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_sizes_and_seconds() {
        assert_eq!(
            date(1_765_757_419_123_456_789),
            "Dec 15 2025 00:10:19.123456789 (1765757419.123456789)"
        );
        assert_eq!(date(0), "Jan 01 1970 00:00:00.000000000 (0.000000000)");
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(human_size(900), "900 B");
        assert_eq!(human_size(15_974), "15.6 KiB");
        assert_eq!(seconds(5_061_164_646), "5.061164646");
    }
}
