//! Wire bytes and type hashes of every generated type, checked against an
//! independent implementation.
//!
//! The oracle is rosbags 0.11.9 (fixtures/rosbags_jazzy.json, written by
//! fixtures/make_fixtures.py), because it implements both CDR and RIHS01 in
//! pure Python and rclpy is not installed yet. When rclpy arrives with the
//! ROS-graph work, add a fixture from rclpy's `serialize_message` and the
//! installed `share/*/msg/*.json` hashes beside this one.
//!
//! Sample recipe (see make_fixtures.py for the authoritative text): one
//! counter per message, visited depth-first in field order; each primitive
//! value and each sequence length takes the next value v in 1..=100. bool: v
//! odd; unsigned: v; signed: -v; float: v + 0.5, negated for even v; string:
//! letter 'a' + v % 26 repeated 2 * (v % 4) + 1 times, cut to its bound;
//! T[N]: N elements; T[] / T[<=N]: v % 4 elements, at most N. The samples
//! are read from the fixture's JSON; `recipe_matches_hand_built_sample`
//! rebuilds one by hand so a drift between the two is noticed.

use std::collections::BTreeSet;

use drill_msgs::{from_cdr, to_cdr, RosMessage, RosService};
use serde_json::Value;

mod drill_test_msgs {
    pub mod msg {
        include!(concat!(env!("OUT_DIR"), "/drill_test_msgs_msg.rs"));
    }
    pub mod srv {
        include!(concat!(env!("OUT_DIR"), "/drill_test_msgs_srv.rs"));
    }
}

use drill_msgs::builtin_interfaces::msg::{Duration, Time};
use drill_msgs::rosgraph_msgs::msg::Clock;
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::service_msgs::msg::ServiceEventInfo;
use drill_msgs::std_msgs::msg::{Float64, Header};
use drill_msgs::{msg, srv};
use drill_test_msgs::msg as test_msg;
use drill_test_msgs::srv as test_srv;

fn fixtures() -> Value {
    serde_json::from_str(include_str!("fixtures/rosbags_jazzy.json"))
        .expect("fixture is valid JSON")
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

/// Checks one type against its fixture entry; returns its name.
fn check<T: RosMessage>(fx: &Value) -> &'static str {
    let name = T::TYPE_NAME;
    let entry = &fx["messages"][name];
    assert!(entry.is_object(), "no fixture for {name}");
    let sample: T =
        serde_json::from_value(entry["sample"].clone()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let bytes = hex(entry["cdr"].as_str().unwrap());
    assert_eq!(hex_of(&to_cdr(&sample)), hex_of(&bytes), "to_cdr of {name}");
    assert_eq!(from_cdr::<T>(&bytes).unwrap(), sample, "from_cdr of {name}");
    assert_eq!(
        T::TYPE_HASH,
        entry["hash"].as_str().unwrap(),
        "hash of {name}"
    );
    name
}

fn hex_of(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

#[test]
fn every_type_matches_rosbags_bytes_and_hash() {
    let fx = fixtures();
    let checked: BTreeSet<&str> = [
        check::<msg::TorqueOnBit>(&fx),
        check::<msg::StringTorsion>(&fx),
        check::<msg::Spectrum>(&fx),
        check::<msg::SafetyState>(&fx),
        check::<msg::StringProfile>(&fx),
        check::<srv::TriggerBrakeRequest>(&fx),
        check::<srv::TriggerBrakeResponse>(&fx),
        check::<srv::ResetTripRequest>(&fx),
        check::<srv::ResetTripResponse>(&fx),
        check::<Time>(&fx),
        check::<Duration>(&fx),
        check::<Header>(&fx),
        check::<Float64>(&fx),
        check::<JointState>(&fx),
        check::<Clock>(&fx),
        check::<ServiceEventInfo>(&fx),
        check::<test_msg::AllPrimitives>(&fx),
        check::<test_msg::Arrays>(&fx),
        check::<test_msg::BoundedStrings>(&fx),
        check::<test_msg::Defaults>(&fx),
        check::<test_msg::Empty>(&fx),
        check::<test_msg::Keywords>(&fx),
        check::<test_msg::Nested>(&fx),
        check::<test_msg::Point>(&fx),
        check::<test_srv::ResetRequest>(&fx),
        check::<test_srv::ResetResponse>(&fx),
    ]
    .into_iter()
    .collect();
    let in_fixture: BTreeSet<&str> = fx["messages"]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(
        checked, in_fixture,
        "every fixture type is checked, and only those"
    );
}

#[test]
fn service_hashes_match_rosbags() {
    let fx = fixtures();
    fn check_srv<S: RosService>(fx: &Value) {
        let entry = &fx["services"][S::TYPE_NAME];
        assert_eq!(
            S::TYPE_HASH,
            entry["hash"].as_str().unwrap(),
            "{}",
            S::TYPE_NAME
        );
        assert_eq!(S::EVENT_TYPE_NAME, entry["event_type"].as_str().unwrap());
        assert_eq!(
            S::EVENT_TYPE_HASH,
            entry["event_hash"].as_str().unwrap(),
            "{}",
            S::EVENT_TYPE_NAME
        );
        // Request and Response hashes are covered with the messages.
        assert_eq!(S::Request::TYPE_NAME, format!("{}_Request", S::TYPE_NAME));
        assert_eq!(S::Response::TYPE_NAME, format!("{}_Response", S::TYPE_NAME));
    }
    check_srv::<srv::TriggerBrake>(&fx);
    check_srv::<srv::ResetTrip>(&fx);
    check_srv::<test_srv::Reset>(&fx);
    assert_eq!(fx["services"].as_object().unwrap().len(), 3);
}

#[test]
fn std_types_have_the_jazzy_hashes_of_rosbags_builtin_store() {
    let fx = fixtures();
    let builtin = &fx["rosbags_builtin_jazzy_hashes"];
    let ours = [
        (Time::TYPE_NAME, Time::TYPE_HASH),
        (Duration::TYPE_NAME, Duration::TYPE_HASH),
        (Header::TYPE_NAME, Header::TYPE_HASH),
        (Float64::TYPE_NAME, Float64::TYPE_HASH),
        (JointState::TYPE_NAME, JointState::TYPE_HASH),
        (Clock::TYPE_NAME, Clock::TYPE_HASH),
    ];
    for (name, hash) in ours {
        assert_eq!(hash, builtin[name].as_str().unwrap(), "{name}");
    }
    // rosbags hashes `char[16] client_gid` as CHAR; rosidl turns .msg char
    // into uint8 first, so Jazzy (and we) hash UINT8. The fixture script
    // proves the corrected value by reproducing the published Jazzy hash of
    // example_interfaces/srv/AddTwoInts, which contains ServiceEventInfo.
    assert_ne!(
        ServiceEventInfo::TYPE_HASH,
        builtin[ServiceEventInfo::TYPE_NAME].as_str().unwrap()
    );
    assert_eq!(
        ServiceEventInfo::TYPE_HASH,
        "RIHS01_41bcbbe07a75c9b52bc96bfd5c24d7f0fc0a08c0cb7921b3373c5732345a6f45"
    );
}

#[test]
fn recipe_matches_hand_built_sample() {
    let fx = fixtures();
    // Counter order: header.stamp.sec, header.stamp.nanosec, header.frame_id,
    // torque_on_bit, weight_on_bit, friction_coefficient, bit_speed, brake_command, brake_force.
    let by_hand = msg::TorqueOnBit {
        header: Header {
            stamp: Time {
                sec: -1,
                nanosec: 2,
            },
            frame_id: "ddddddd".into(),
        },
        torque_on_bit: -4.5,
        weight_on_bit: 5.5,
        friction_coefficient: -6.5,
        bit_speed: 7.5,
        brake_command: -8.5,
        brake_force: 9.5,
    };
    let from_json: msg::TorqueOnBit =
        serde_json::from_value(fx["messages"][msg::TorqueOnBit::TYPE_NAME]["sample"].clone())
            .unwrap();
    assert_eq!(by_hand, from_json);
}

#[test]
fn perturbed_bytes_or_definition_do_not_match() {
    let fx = fixtures();
    let entry = &fx["messages"][msg::TorqueOnBit::TYPE_NAME];
    let mut bytes = hex(entry["cdr"].as_str().unwrap());
    let sample: msg::TorqueOnBit = serde_json::from_value(entry["sample"].clone()).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x01;
    assert_ne!(from_cdr::<msg::TorqueOnBit>(&bytes).unwrap(), sample);

    let hash_of = |torque_on_bit: &str| {
        let mut reg = drill_msgs_codegen::Registry::new();
        let deps = env!("CARGO_MANIFEST_DIR").to_string() + "/deps/";
        reg.load_package_dir(
            "builtin_interfaces",
            format!("{deps}builtin_interfaces").as_ref(),
        )
        .unwrap();
        reg.load_package_dir("std_msgs", format!("{deps}std_msgs").as_ref())
            .unwrap();
        reg.add_message_text(
            "drill_msgs",
            "TorqueOnBit",
            "TorqueOnBit.msg",
            torque_on_bit,
        )
        .unwrap();
        let spec = reg.message("drill_msgs/msg/TorqueOnBit").unwrap();
        drill_msgs_codegen::hash::message_description(&reg, spec)
            .unwrap()
            .rihs01()
    };
    let original = include_str!("../msg/TorqueOnBit.msg");
    let expected = entry["hash"].as_str().unwrap();
    assert_eq!(hash_of(original), expected);
    let perturbed = original.replace("float64 bit_speed", "float32 bit_speed");
    assert_ne!(perturbed, original);
    assert_ne!(hash_of(&perturbed), expected);
}

#[test]
fn definition_is_ros2msg_concatenation() {
    let def = msg::TorqueOnBit::DEFINITION;
    let own = include_str!("../msg/TorqueOnBit.msg");
    assert!(def.starts_with(own.trim_end()), "{def}");
    let sep = "=".repeat(80);
    let deps = format!(
        "\n{sep}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
         {sep}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    );
    assert_eq!(&def[own.trim_end().len()..], deps);
    assert_eq!(def.matches(&sep).count(), 2);
    assert_eq!(Time::DEFINITION, "int32 sec\nuint32 nanosec\n");
}

#[test]
fn defaults_and_constants_come_from_the_msg_file() {
    let d = test_msg::Defaults::default();
    assert_eq!(d.count, 42);
    assert_eq!(d.gain, -0.5);
    assert_eq!(d.small, 1e-3_f32);
    assert!(d.enabled);
    assert_eq!(d.name, "drill");
    assert_eq!(d.code, "ab");
    assert_eq!(d.weights, [1.0, 2.5, -3.0]);
    assert_eq!(d.tags, ["a", "b, c"]);
    assert_eq!(d.few, [1, 2]);
    assert_eq!(d.pair, [-128, 127]);
    assert_eq!(d.integer_written, 3.0);
    assert_eq!(d.plain, 0);
    assert_eq!(test_msg::Defaults::MIN_I64, i64::MIN);
    assert_eq!(test_msg::Defaults::MAX_U64, u64::MAX);
    assert_eq!(test_msg::Defaults::RATIO, 0.25);
    const { assert!(test_msg::Defaults::ENABLED) };
    assert_eq!(test_msg::Defaults::GREETING, "hi, there");
    assert_eq!(test_msg::Defaults::UNQUOTED, "plain text");
    assert_eq!((test_msg::Defaults::TAG, test_msg::Defaults::MARK), (7, 65));
    assert_eq!(srv::TriggerBrakeRequest::MODE_RAMP, 1);

    let a = test_msg::Arrays::default();
    assert_eq!(a.long_array, [0; 40]);
    assert_eq!(a.names, ["", "", ""]);
    assert!(a.floats.is_empty());
    let n = test_msg::Nested::default();
    assert_eq!(
        n.corners,
        [
            test_msg::Point {
                x: 0.0,
                y: 0.0,
                z: 0.0
            },
            test_msg::Point::default()
        ]
    );
    assert_eq!(n.keywords.r#type, 0);
    assert_eq!(
        test_msg::Empty::default().structure_needs_at_least_one_member,
        0
    );
}
