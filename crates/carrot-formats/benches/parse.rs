//! Parsing a course file of 1,000,008 transition rows (83,334 states x 4
//! actions x 3 successors, `s a s' - p moved`, then one reward row per
//! state: 26 MB), generated in memory from a fixed seed, with
//! [`parse_course`]. Throughput is in bytes of text.

use carrot_formats::course::parse_course;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

/// splitmix64, so that the text is the same on every run and machine.
struct Draw(u64);

impl Draw {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % n
    }
}

/// The course text: `states` states, 4 actions, 3 distinct successors per pair.
fn course_text(states: u64) -> String {
    use std::fmt::Write as _;
    let mut d = Draw(1);
    let mut out = String::from("# synthetic\n");
    for s in 0..states {
        for a in 0..4 {
            let mut next = [0u64; 3];
            for k in 0..3 {
                next[k] = loop {
                    let n = d.below(states);
                    if !next[..k].contains(&n) {
                        break n;
                    }
                };
            }
            for (n, p) in next.iter().zip([0.5, 0.3, 0.2]) {
                let _ = writeln!(out, "{s} {a} {n} - {p} moved");
            }
        }
    }
    for s in 0..states {
        let _ = writeln!(out, "{s} {}", d.below(21) as i64 - 10);
    }
    out
}

fn parse(c: &mut Criterion) {
    let text = course_text(83_334);
    let mdp = parse_course(&text, "synthetic.course").expect("a valid model");
    eprintln!(
        "course text: {} bytes, {} transitions; model: {} bytes",
        text.len(),
        mdp.num_transitions(),
        mdp.memory_bytes()
    );
    drop(mdp);
    let mut group = c.benchmark_group("parse");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(text.len() as u64));
    group.bench_function("course_1m_rows", |b| b.iter(|| parse_course(&text, "synthetic.course").expect("valid")));
    group.finish();
}

criterion_group!(benches, parse);
criterion_main!(benches);
