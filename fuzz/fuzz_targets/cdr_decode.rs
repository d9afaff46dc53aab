//! CDR decoding of every type drill_msgs exports.
//!
//! The same bytes are offered to `from_cdr` of each message and each service request and
//! response type. Decoding must return `Ok` or `Err`, never panic, and never allocate beyond
//! what the input can describe (scripts/fuzz.sh runs this target with `-malloc_limit_mb`, and
//! the re-encoded size is checked below). When it succeeds, the value must survive the round
//! trip: encoding it and decoding that again gives an equal value (bit-equal bytes, so NaN
//! payloads and -0.0 count too).
//!
//! scripts/fuzz.sh checks that every .msg/.srv of drill_msgs appears in TYPES below.

#![no_main]

use drill_msgs::{
    builtin_interfaces, from_cdr, msg, rosgraph_msgs, sensor_msgs, service_msgs, srv, std_msgs,
    to_cdr, RosMessage,
};
use libfuzzer_sys::fuzz_target;

fn round_trip<T: RosMessage>(data: &[u8]) {
    let Ok(v) = from_cdr::<T>(data) else {
        return;
    };
    let name = T::TYPE_NAME;
    let bytes = to_cdr(&v);
    // A decoded value holds nothing the input did not spell out: strings and sequences carry
    // their lengths, so the re-encoding can grow only by terminators and alignment padding.
    assert!(
        bytes.len() <= 2 * data.len() + 16,
        "{name}: {} input bytes decode to a value of {} bytes",
        data.len(),
        bytes.len()
    );
    let w: T = from_cdr(&bytes)
        .unwrap_or_else(|e| panic!("{name}: re-encoded value does not decode: {e}\n{v:?}"));
    assert_eq!(
        to_cdr(&w),
        bytes,
        "{name}: round trip changed the value\n{v:?}\n{w:?}"
    );
    // `v != v` only where a float is NaN; equal bytes decide those.
    #[allow(clippy::eq_op)]
    let has_nan = v != v;
    assert!(
        w == v || has_nan,
        "{name}: round trip changed the value\n{v:?}\n{w:?}"
    );
}

macro_rules! all_types {
    ($($t:ty),* $(,)?) => {
        fn decode_all(data: &[u8]) {
            $(round_trip::<$t>(data);)*
        }
    };
}

// TYPES (kept in step with drill_msgs/msg, srv and deps by scripts/fuzz.sh)
all_types!(
    msg::SafetyState,
    msg::Spectrum,
    msg::StringTorsion,
    msg::TorqueOnBit,
    srv::ResetTripRequest,
    srv::ResetTripResponse,
    srv::TriggerBrakeRequest,
    srv::TriggerBrakeResponse,
    builtin_interfaces::msg::Duration,
    builtin_interfaces::msg::Time,
    rosgraph_msgs::msg::Clock,
    sensor_msgs::msg::JointState,
    service_msgs::msg::ServiceEventInfo,
    std_msgs::msg::Float64,
    std_msgs::msg::Header,
    std_msgs::msg::String,
);

fuzz_target!(|data: &[u8]| {
    decode_all(data);
});
