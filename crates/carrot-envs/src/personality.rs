//! `personality`: the course's Agent_with_Personality.
//!
//! A person has a mood the agent cannot see; it senses only a percept, and
//! acts on the person:
//!
//! | index | state (mood) | action    | percept | reward on entering |
//! |-------|--------------|-----------|---------|--------------------|
//! | 0     | happy        | smile     | smile   | 10                 |
//! | 1     | sad          | hit       | cry     | -10                |
//! | 2     | mad          | tell-joke | glare   | -5                 |
//! | 3     | bored        | tickle    | snore   | 0                  |
//!
//! The transitions are the rows of the course format,
//! `state action next-state percept probability output-string`. The course
//! text gives five of them; they come first in [`ROWS`], exactly as given:
//!
//! ```text
//! 0 0 0 0 0.8 It makes me happy when you smile
//! 0 0 2 2 0.2 Argh! Quit smiling at me!!!
//! 0 1 0 0 0.1 Oh, Im so happy I dont care if you hit me
//! 0 1 2 2 0.6 HEY!!! Quit hitting me
//! 0 1 1 1 0.3 Boo hoo, dont be hitting me
//! ```
//!
//! The other 14 pairs are completed in the same spirit, each row with an
//! output string of its own. In the text's rows the percept equals the mood;
//! in the completed rows it sometimes does not (a sad person may glare, a
//! bored one smile politely, a happy one cry with laughter), so that learning
//! over percepts (`--observe percept`) is a different problem from learning
//! over moods. The probabilities of every pair are decimal fractions whose sum,
//! taken in row order, is exactly 1.0 in floating point.
//!
//! No state is terminal; the start is happy; discount γ = 0.9.
//!
//! The same table ships as `examples/personality.course`, so that the file and
//! this model agree row for row.

use std::fmt;

use carrot_core::{Mdp, MdpBuilder, ModelError, OutcomeSpec};

/// The registry name.
pub const NAME: &str = "personality";

/// The moods, states 0..3.
pub const STATES: [&str; 4] = ["happy", "sad", "mad", "bored"];
/// The actions 0..3.
pub const ACTIONS: [&str; 4] = ["smile", "hit", "tell-joke", "tickle"];
/// The percepts 0..3.
pub const PERCEPTS: [&str; 4] = ["smile", "cry", "glare", "snore"];
/// The reward received on entering each mood.
pub const REWARDS: [f64; 4] = [10.0, -10.0, -5.0, 0.0];
/// The discount γ.
pub const DISCOUNT: f64 = 0.9;
/// The start state (happy).
pub const START: usize = 0;

/// One transition row of the course format.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// The state.
    pub state: usize,
    /// The action.
    pub action: usize,
    /// The next state.
    pub next: usize,
    /// The percept sensed.
    pub percept: usize,
    /// The probability.
    pub prob: f64,
    /// The output string.
    pub text: &'static str,
}

impl fmt::Display for Row {
    /// The row as a line of the course format.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {} {} {} {} {}", self.state, self.action, self.next, self.percept, self.prob, self.text)
    }
}

const fn row(state: usize, action: usize, next: usize, percept: usize, prob: f64, text: &'static str) -> Row {
    Row { state, action, next, percept, prob, text }
}

/// Every transition row, grouped by (state, action) in order; the course
/// text's five rows first.
pub const ROWS: &[Row] = &[
    // happy, smile (given)
    row(0, 0, 0, 0, 0.8, "It makes me happy when you smile"),
    row(0, 0, 2, 2, 0.2, "Argh! Quit smiling at me!!!"),
    // happy, hit (given)
    row(0, 1, 0, 0, 0.1, "Oh, Im so happy I dont care if you hit me"),
    row(0, 1, 2, 2, 0.6, "HEY!!! Quit hitting me"),
    row(0, 1, 1, 1, 0.3, "Boo hoo, dont be hitting me"),
    // happy, tell-joke
    row(0, 2, 0, 0, 0.7, "Ha ha! That one gets me every time"),
    row(0, 2, 3, 3, 0.1, "Heard it before, wake me when its over"),
    row(0, 2, 3, 0, 0.2, "Heh, good one"),
    // happy, tickle
    row(0, 3, 0, 0, 0.6, "Hee hee, stop it, that tickles!"),
    row(0, 3, 2, 2, 0.1, "Enough tickling, I mean it"),
    row(0, 3, 0, 1, 0.3, "Ha ha ha, Im laughing so hard Im crying"),
    // sad, smile
    row(1, 0, 0, 0, 0.3, "Thanks, I needed a friendly face"),
    row(1, 0, 1, 1, 0.5, "Smiling at me wont fix anything"),
    row(1, 0, 1, 2, 0.2, "Dont you dare smile at me right now"),
    // sad, hit
    row(1, 1, 1, 1, 0.6, "Why would you hit me when Im already down"),
    row(1, 1, 2, 2, 0.4, "That is the last straw!!!"),
    // sad, tell-joke
    row(1, 2, 0, 0, 0.4, "Ha, ok, that one cheered me up"),
    row(1, 2, 1, 0, 0.1, "Im smiling but I still feel awful"),
    row(1, 2, 1, 1, 0.5, "Jokes wont make it better"),
    // sad, tickle
    row(1, 3, 0, 0, 0.3, "Hee hee, ok, I feel a little better"),
    row(1, 3, 1, 2, 0.2, "Leave me alone, I want to be sad"),
    row(1, 3, 3, 3, 0.5, "Meh. Im going back to bed"),
    // mad, smile
    row(2, 0, 2, 2, 0.5, "Wipe that grin off your face"),
    row(2, 0, 3, 3, 0.3, "Fine. Whatever."),
    row(2, 0, 0, 0, 0.2, "Ok, ok, I cant stay mad at you"),
    // mad, hit
    row(2, 1, 2, 2, 0.7, "You want a fight? HEY!!!"),
    row(2, 1, 1, 1, 0.1, "Now you made me cry"),
    row(2, 1, 1, 2, 0.2, "That hurt and I will never forgive you"),
    // mad, tell-joke
    row(2, 2, 2, 2, 0.5, "This is no time for jokes"),
    row(2, 2, 0, 0, 0.4, "Ha! Ok, you got me, Im not mad anymore"),
    row(2, 2, 3, 2, 0.1, "Not funny. Not funny at all."),
    // mad, tickle
    row(2, 3, 2, 2, 0.6, "Dont touch me!!!"),
    row(2, 3, 0, 0, 0.1, "Stop it... ha ha... ok you win"),
    row(2, 3, 1, 1, 0.3, "You always do this, its not fair"),
    // bored, smile
    row(3, 0, 3, 3, 0.6, "Zzz..."),
    row(3, 0, 0, 0, 0.1, "Oh hi, nice to see you"),
    row(3, 0, 3, 0, 0.3, "Polite smile. Still bored."),
    // bored, hit
    row(3, 1, 2, 2, 0.5, "Hey! I was minding my own business"),
    row(3, 1, 1, 1, 0.4, "Ow, that was mean"),
    row(3, 1, 3, 3, 0.1, "Did you just hit me? Whatever."),
    // bored, tell-joke
    row(3, 2, 0, 0, 0.5, "Ha ha! Tell me another one"),
    row(3, 2, 3, 3, 0.3, "Heard that one before"),
    row(3, 2, 3, 0, 0.2, "Heh. Mildly amusing."),
    // bored, tickle
    row(3, 3, 0, 0, 0.7, "Ha ha ha, finally something to do"),
    row(3, 3, 3, 3, 0.1, "Mmm... five more minutes..."),
    row(3, 3, 2, 2, 0.2, "Hey, I was napping!"),
];

fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// Build the model with discount `discount`.
pub fn build(discount: f64) -> Result<Mdp, ModelError> {
    let mut b = MdpBuilder::new(STATES.len(), ACTIONS.len());
    b.name(NAME)
        .state_names(names(&STATES))
        .action_names(names(&ACTIONS))
        .percept_names(names(&PERCEPTS))
        .state_rewards(REWARDS.to_vec())
        .start(vec![(START, 1.0)])
        .discount(discount);
    for r in ROWS {
        b.outcome(r.state, r.action, OutcomeSpec::new(r.next, r.prob, 0.0).percept(r.percept).text(r.text));
    }
    b.build()
}

/// Agent_with_Personality with the discount 0.9.
pub fn personality() -> Mdp {
    build(DISCOUNT).expect("Agent_with_Personality is a valid model")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    /// The course file, as shipped under `examples/`.
    const COURSE_FILE: &str = include_str!("../../../examples/personality.course");

    #[test]
    fn the_texts_rows_come_first_exactly() {
        let given = [
            "0 0 0 0 0.8 It makes me happy when you smile",
            "0 0 2 2 0.2 Argh! Quit smiling at me!!!",
            "0 1 0 0 0.1 Oh, Im so happy I dont care if you hit me",
            "0 1 2 2 0.6 HEY!!! Quit hitting me",
            "0 1 1 1 0.3 Boo hoo, dont be hitting me",
        ];
        let first: Vec<String> = ROWS[..5].iter().map(|r| r.to_string()).collect();
        assert_eq!(first, given);
    }

    #[test]
    fn every_pair_sums_to_exactly_one_in_row_order() {
        let mut seen = Vec::new();
        let mut i = 0;
        while i < ROWS.len() {
            let (s, a) = (ROWS[i].state, ROWS[i].action);
            let mut sum = 0.0;
            while i < ROWS.len() && (ROWS[i].state, ROWS[i].action) == (s, a) {
                sum += ROWS[i].prob;
                i += 1;
            }
            assert_eq!(sum, 1.0, "pair ({s}, {a})");
            seen.push((s, a));
        }
        // all 16 pairs, each once, in order
        let all: Vec<(usize, usize)> = (0..4).flat_map(|s| (0..4).map(move |a| (s, a))).collect();
        assert_eq!(seen, all);
    }

    #[test]
    fn output_strings_are_all_different_and_non_empty() {
        let texts: HashSet<&str> = ROWS.iter().map(|r| r.text).collect();
        assert_eq!(texts.len(), ROWS.len());
        assert!(ROWS.iter().all(|r| !r.text.is_empty() && r.text.trim() == r.text && !r.text.contains('#')));
    }

    #[test]
    fn percepts_do_not_give_the_mood_away() {
        assert!(ROWS.iter().filter(|r| r.percept != r.next).count() >= 5);
        // some percept is sensed in more than one mood
        for p in [0, 1, 2] {
            let moods: HashSet<usize> = ROWS.iter().filter(|r| r.percept == p).map(|r| r.next).collect();
            assert!(moods.len() > 1, "percept {p} is sensed only in {moods:?}");
        }
    }

    #[test]
    fn the_model_follows_the_table() {
        let m = personality();
        assert_eq!(m.name(), "personality");
        assert_eq!(m.state_names(), STATES);
        assert_eq!(m.action_names(), ACTIONS);
        assert_eq!(m.percept_names(), PERCEPTS);
        assert_eq!(m.num_percepts(), Some(4));
        assert_eq!(m.state_rewards(), Some(&REWARDS[..]));
        assert_eq!(m.start(), [(0, 1.0)]);
        assert_eq!(m.discount(), 0.9);
        assert_eq!(m.num_transitions(), ROWS.len());
        assert!((0..4).all(|s| !m.is_terminal(s)));
        let mut rows = ROWS.iter();
        for s in 0..4 {
            for a in 0..4 {
                for o in m.outcomes(s, a) {
                    let r = rows.next().unwrap();
                    assert_eq!((r.state, r.action), (s, a));
                    assert_eq!((o.next, o.percept, o.prob, o.text), (r.next, Some(r.percept), r.prob, r.text));
                    assert_eq!(o.reward, REWARDS[r.next]);
                    assert!(!o.terminated);
                }
            }
        }
        assert!(rows.next().is_none());
        // happy, hit: 0.1 x 10 + 0.6 x -5 + 0.3 x -10
        assert!((m.expected_reward(0, 1) - (1.0 - 3.0 - 3.0)).abs() < 1e-12);
    }

    /// The example file shows the same table: its declarations, then the
    /// transition rows in order, then the reward rows.
    #[test]
    fn the_example_file_shows_the_table() {
        let lines: Vec<&str> =
            COURSE_FILE.lines().map(str::trim_end).filter(|l| !l.is_empty() && !l.starts_with('#')).collect();
        let decls = [
            "states: happy sad mad bored",
            "actions: smile hit tell-joke tickle",
            "percepts: smile cry glare snore",
            "discount: 0.9",
            "start: 0",
        ];
        assert_eq!(&lines[..5], decls);
        let rows: Vec<String> = ROWS.iter().map(|r| r.to_string()).collect();
        assert_eq!(&lines[5..5 + ROWS.len()], rows.as_slice());
        assert_eq!(&lines[5 + ROWS.len()..], ["0 10", "1 -10", "2 -5", "3 0"]);
        assert_eq!(STATES.join(" "), "happy sad mad bored");
    }
}
