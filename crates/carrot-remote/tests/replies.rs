//! No reply, however malformed or oversized, makes the client panic or
//! accept a spec over its caps.

use carrot_remote::protocol::{decode_reply, ResetReply, StepReply};
use carrot_remote::{Limits, ReplyError, SpecReply};
use proptest::prelude::*;

fn small_limits() -> Limits {
    Limits { max_states: 1000, max_actions: 10, max_percepts: 1000, max_cells: 2000, ..Limits::default() }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_reply_bytes_decode_or_fail_without_panicking(line in proptest::collection::vec(any::<u8>(), 0..300)) {
        if let Ok(spec) = decode_reply::<SpecReply>(&line) {
            let _ = spec.check(&Limits::default());
        }
        let _ = decode_reply::<ResetReply>(&line);
        let _ = decode_reply::<StepReply>(&line);
    }

    #[test]
    fn a_spec_that_passes_its_check_is_within_every_cap(
        states in prop_oneof![Just(None), (0u64..3000).prop_map(Some), any::<u64>().prop_map(Some)],
        actions in prop_oneof![0u64..20, any::<u64>()],
        percepts in prop_oneof![Just(None), (0u64..3000).prop_map(Some)],
        names in proptest::option::of(proptest::collection::vec(".{0,12}", 0..4)),
    ) {
        let mut obj = serde_json::json!({"protocol": 1, "states": states, "actions": actions});
        if let Some(p) = percepts {
            obj["percepts"] = p.into();
        }
        if let Some(n) = &names {
            obj["action_names"] = serde_json::json!(n);
        }
        let line = obj.to_string();
        let limits = small_limits();
        match decode_reply::<SpecReply>(line.as_bytes()) {
            Ok(spec) => {
                if spec.check(&limits).is_ok() {
                    let rows = spec.states.unwrap_or(0).max(spec.percepts.unwrap_or(0));
                    prop_assert!(spec.states.unwrap_or(0) <= limits.max_states);
                    prop_assert!(spec.percepts.unwrap_or(0) <= limits.max_percepts);
                    prop_assert!((1..=limits.max_actions).contains(&spec.actions));
                    prop_assert!(rows * spec.actions <= limits.max_cells);
                    let names = spec.action_names.clone().unwrap_or_default();
                    prop_assert!(names.iter().all(|n| !n.chars().any(char::is_control)));
                }
            }
            Err(ReplyError::Fields(_)) => {}
            Err(e) => prop_assert!(false, "a JSON object is not {e}"),
        }
    }
}

#[test]
fn an_error_reply_is_a_refusal_with_its_code() {
    let e = decode_reply::<StepReply>(br#"{"error":{"code":"episode_over","message":"reset first"}}"#).unwrap_err();
    assert_eq!(e, ReplyError::Refused { code: "episode_over".into(), message: "reset first".into() });
    let e = decode_reply::<StepReply>(b"[1,2]").unwrap_err();
    assert_eq!(e, ReplyError::NotJson("expected a JSON object".into()));
}
