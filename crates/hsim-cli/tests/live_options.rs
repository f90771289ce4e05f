//! The mutation property over the live view's options: `--speed`, `--port` and `--threads`
//! given values drawn from mutations of their defaults (non-finite, zero, negative, tiny, huge,
//! not a number at all). The library accepts exactly the values inside the documented bounds;
//! the binary refuses every other one with exit code 2, naming the option, before it serves,
//! runs or writes anything.

use crate::common;

use common::hsim;
use hsim::log::live::Speed;
use hybrid_core::SplitMix64;

/// A `--speed` value as text, and whether it lies in [`Speed::MIN`], [`Speed::MAX`].
fn speed_mutant(rng: &mut SplitMix64) -> (String, Option<f64>) {
    const TEXTS: [&str; 6] = ["nan", "inf", "-inf", "abc", "", "1e"];
    let k = (rng.next_u64() % 10) as usize;
    if k < TEXTS.len() && rng.next_u64().is_multiple_of(3) {
        let t = TEXTS[k];
        return (t.to_string(), t.parse::<f64>().ok());
    }
    // A power of ten, half the time near the bounds (1e-9 to 1e12), else from 1e-320 to 1e320
    // (0 and inf at the ends); a sign; a mantissa.
    let exp = match rng.next_u64() % 2 {
        0 => (rng.next_u64() % 22) as i32 - 9,
        _ => (rng.next_u64() % 641) as i32 - 320,
    };
    let mantissa = 1.0 + (rng.next_u64() % 9) as f64;
    let sign = if rng.next_u64().is_multiple_of(5) {
        -1.0
    } else {
        1.0
    };
    let v: f64 = format!("{}e{exp}", sign * mantissa).parse().unwrap();
    (format!("{v:e}"), Some(v))
}

#[test]
fn live_speeds_inside_the_bounds_are_accepted_and_every_other_is_refused_naming_it() {
    let mut rng = SplitMix64::new(30);
    let (mut accepted, mut refused) = (0, 0);
    for case in 0..4000u32 {
        let (text, value) = speed_mutant(&mut rng);
        let inside = value.is_some_and(|v| (Speed::MIN..=Speed::MAX).contains(&v));
        match value.map(Speed::new) {
            Some(Ok(s)) => {
                assert!(inside, "{text} accepted");
                assert_eq!(s.get(), value.unwrap());
                accepted += 1;
            }
            Some(Err(e)) => {
                assert!(!inside, "{text} refused: {e}");
                assert!(e.to_string().contains("--speed"), "{e}");
                refused += 1;
            }
            None => refused += 1,
        }
        // The binary, on a sample of the refused values (each a process).
        if !inside && case.is_multiple_of(40) {
            let d = common::tmpdir("live-options", &format!("speed{case}"));
            let out_dir = d.join("out");
            let scenario = common::scenarios().join("pm_no_obstacle.toml");
            let o = hsim(&[
                "run",
                "--live",
                &format!("--speed={text}"),
                "--out",
                out_dir.to_str().unwrap(),
                scenario.to_str().unwrap(),
            ]);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "--speed {text:?}: {err}");
            assert!(err.contains("--speed"), "--speed {text:?}: {err}");
            assert!(common::files_in(&out_dir).is_empty(), "--speed {text:?}");
        }
    }
    // Both sides of the bound were drawn often.
    assert!(accepted > 200 && refused > 200, "{accepted} {refused}");
}

#[test]
fn ports_and_thread_counts_out_of_range_are_refused_naming_the_option() {
    let scenario = common::scenarios().join("pm_no_obstacle.toml");
    let d = common::tmpdir("live-options", "port");
    let out_dir = d.join("out");
    let max = hsim::progress::max_threads();
    let cases = [
        ("--port", "65536".to_string()),
        ("--port", "-1".to_string()),
        ("--port", "8e3".to_string()),
        ("--port", "abc".to_string()),
        ("--threads", (max + 1).to_string()),
        ("--threads", "-2".to_string()),
        ("--threads", "1e3".to_string()),
        ("--threads", u64::MAX.to_string()),
    ];
    for (option, value) in cases {
        let o = hsim(&[
            "run",
            "--live",
            &format!("{option}={value}"),
            "--out",
            out_dir.to_str().unwrap(),
            scenario.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{option} {value}: {err}");
        assert!(err.contains(option), "{option} {value}: {err}");
        assert!(common::files_in(&out_dir).is_empty(), "{option} {value}");
    }
    // Every count up to the machine's bound makes a pool.
    for n in [0, 1, max] {
        hsim::progress::pool(Some(n)).unwrap();
    }
    assert!(hsim::progress::pool(Some(max + 1)).is_err());
}
