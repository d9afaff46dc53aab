//! `drill_bag`: rosbag2 bags of the drill graph. `drill_bag record -o DIR [TOPIC...]
//! [--ros-args ...]` (see [`drill_ros::bag_node`]), `drill_bag info DIR` and `drill_bag reindex DIR`
//! (see [`drill_bag`]), `drill_bag play DIR [--rate R] [--loop] [--topics T...] [--clock]`.
//! Errors exit with status 2.

use clap::{Parser, Subcommand};
use drill_ros::bag_node;
use drill_ros::RosArgs;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "drill_bag",
    about = "Record and inspect rosbag2 (MCAP) bags of the drill graph"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Record topics into a new bag directory until Ctrl-C (SIGINT) or SIGTERM.
    Record {
        /// The bag directory to create; it must not exist.
        #[arg(short, long)]
        output: PathBuf,
        /// Topics to record (default: the `record` topics of drill_ros/topics.yaml: every stream and the safety state).
        topics: Vec<String>,
        /// Start a new .mcap file every this many seconds of recording (as `ros2 bag record -d`).
        #[arg(short = 'd', long, value_parser = positive_seconds)]
        max_bag_duration: Option<f64>,
        /// Start a new .mcap file once the open one holds this many bytes (as `ros2 bag record
        /// -b`); checked at each chunk flush (every 0.5 s), so a file may end one chunk past it.
        #[arg(short = 'b', long, value_name = "BYTES", value_parser = clap::value_parser!(u64).range(1..))]
        max_bag_size: Option<u64>,
    },
    /// Make a bag whose recorder was killed readable by every rosbag2 reader (as `ros2 bag
    /// reindex`): finished MCAP files and metadata.yaml; the originals are kept as *.unfinished.
    Reindex { bag: PathBuf },
    /// Print what `ros2 bag info` prints; works on a bag whose recorder was killed, too.
    Info { bag: PathBuf },
    /// Republish a bag with its recorded timing (as `ros2 bag play`).
    Play {
        bag: PathBuf,
        /// Replay speed factor (2 = twice as fast as recorded).
        #[arg(short, long, default_value_t = 1.0, value_parser = positive_rate)]
        rate: f64,
        /// Start again from the beginning when the bag ends, until Ctrl-C.
        #[arg(short, long = "loop")]
        looped: bool,
        /// Only these topics (default: every topic in the bag).
        #[arg(long, num_args = 1..)]
        topics: Vec<String>,
        /// Publish /clock (rosgraph_msgs/Clock) with each message's recorded publish time.
        #[arg(long)]
        clock: bool,
        /// Before the first message, wait up to this many seconds for a subscriber on every topic.
        #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
        wait_for_subscribers: Option<f64>,
        /// Start this many seconds into the bag (its log time); earlier chunks are not read.
        #[arg(long, value_name = "SECONDS", default_value_t = 0.0, allow_negative_numbers = true,
              value_parser = non_negative_seconds)]
        start_offset: f64,
        /// Play only this many seconds of the bag from where playback starts.
        #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = positive_seconds)]
        playback_duration: Option<f64>,
    },
}

fn main() -> ExitCode {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    // `--ros-args` sections belong to the node; clap sees the rest.
    let ros = match RosArgs::parse(argv.clone()) {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    let cli = Cli::parse_from(std::iter::once("drill_bag".to_string()).chain(ros.other));
    let result = match cli.command {
        Command::Record {
            output,
            topics,
            max_bag_duration,
            max_bag_size,
        } => {
            let topics = if topics.is_empty() {
                bag_node::default_topics().map(str::to_string).collect()
            } else {
                topics
            };
            let split = bag_node::Split {
                duration: max_bag_duration.map(Duration::from_secs_f64),
                bytes: max_bag_size,
            };
            bag_node::record(argv, &output, &topics, split).map_err(|e| e.to_string())
        }
        Command::Play {
            bag,
            rate,
            looped,
            topics,
            clock,
            wait_for_subscribers,
            start_offset,
            playback_duration,
        } => {
            let o = bag_node::PlayOptions {
                rate,
                looped,
                topics,
                clock,
                wait_for_subscribers: wait_for_subscribers.map(Duration::from_secs_f64),
                start_offset: Duration::from_secs_f64(start_offset),
                playback_duration: playback_duration.map(Duration::from_secs_f64),
            };
            bag_node::play(argv, &bag, &o).map_err(|e| e.to_string())
        }
        Command::Reindex { bag } => drill_bag::reindex(&bag)
            .map(|r| {
                for (f, n) in &r.files {
                    println!("{f}: {n} messages");
                }
                for k in &r.kept {
                    println!("kept the original as {}", k.display());
                }
                println!("{}: reindexed, {} messages", bag.display(), r.messages);
            })
            .map_err(|e| e.to_string()),
        Command::Info { bag } => drill_bag::info(&bag)
            .map(|i| print!("{}", drill_bag::format::info_text(&i)))
            .map_err(|e| e.to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(&e),
    }
}

/// Longer than any recording (about 31 years); also what a `Duration` can hold safely.
const MAX_SECONDS: f64 = 1e9;

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v <= MAX_SECONDS => Ok(v),
        _ => Err(format!(
            "'{s}' is not a number of seconds in (0, {MAX_SECONDS:e}]"
        )),
    }
}

fn non_negative_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=MAX_SECONDS).contains(&v) => Ok(v),
        _ => Err(format!(
            "'{s}' is not a number of seconds in [0, {MAX_SECONDS:e}]"
        )),
    }
}

fn positive_rate(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1000.0 => Ok(v),
        _ => Err(format!("'{s}' is not a rate in (0, 1000]")),
    }
}

fn fail(e: &str) -> ExitCode {
    eprintln!("drill_bag: error: {e}");
    ExitCode::from(2)
}
