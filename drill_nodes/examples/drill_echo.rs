//! Test tool: republishes every drill_msgs message it receives on `echo_in/<type>` to
//! `echo_out/<type>` unchanged, so that a test proves each type crosses rclpy -> Rust (decode)
//! and Rust -> rclpy (encode). Built by `make test-ros`; not a product node.

use drill_core::params::ParamSet;
use drill_msgs::msg::{Spectrum, StringTorsion, TorqueOnBit};
use drill_ros::{qos, type_name, RosNode};
use ros2_client::{Publisher, Subscription};
use std::process::ExitCode;

struct Pipe<T: drill_msgs::RosMessage + ros2_client::Message + 'static> {
    sub: Subscription<T>,
    publ: Publisher<T>,
}

fn pipe<T>(n: &mut RosNode, name: &str) -> Pipe<T>
where
    T: drill_msgs::RosMessage + ros2_client::Message + 'static,
{
    let t = n
        .topic(&format!("echo_in/{name}"), type_name::<T>(), &qos::stream())
        .unwrap();
    let sub = n.node.create_subscription(&t, None).unwrap();
    let t = n
        .topic(
            &format!("echo_out/{name}"),
            type_name::<T>(),
            &qos::stream(),
        )
        .unwrap();
    let publ = n.node.create_publisher(&t, None).unwrap();
    Pipe { sub, publ }
}

impl<T: drill_msgs::RosMessage + ros2_client::Message + 'static> Pipe<T> {
    fn pump(&self) -> bool {
        let mut any = false;
        while let Ok(Some((m, _))) = self.sub.take() {
            let _ = self.publ.publish(m);
            any = true;
        }
        any
    }
}

fn main() -> ExitCode {
    let mut n = match RosNode::start(
        "drill_echo",
        std::env::args().skip(1),
        ParamSet::new(&[]),
        &[],
    ) {
        Ok(n) => n,
        Err(e) => {
            eprintln!("drill_echo: error: {e}");
            return ExitCode::from(2);
        }
    };
    let a: Pipe<TorqueOnBit> = pipe(&mut n, "torque_on_bit");
    let b: Pipe<StringTorsion> = pipe(&mut n, "string_torsion");
    let c: Pipe<Spectrum> = pipe(&mut n, "spectrum");
    while n.running() {
        n.poll_params();
        let any = a.pump() | b.pump() | c.pump();
        if !any {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
    }
    ExitCode::SUCCESS
}
