//! The replay journal's format: every kind of record reads back, a damaged tail is found.

use super::journal::*;
use crate::sim::journal::Note;

fn all() -> Vec<Entry> {
    vec![
        Entry::Header("{\"v\":1}".into()),
        Entry::Incoming {
            now_ns: 123,
            link: 4,
            group: 1,
            from: "127.0.0.1:14550".parse().expect("addr"),
            frame: vec![0xFD, 1, 2, 3],
        },
        Entry::Tick { now_ns: 9 },
        Entry::Event {
            vehicle: 2,
            what: "Landed".into(),
        },
        Entry::Notice {
            severity: 3,
            text: "hello".into(),
        },
        Entry::Open { links: vec![1, 7] },
        Entry::Sent {
            vehicle: 0,
            note: None,
        },
        Entry::Sent {
            vehicle: 0,
            note: Some(Note::Takeoff(2.5)),
        },
        Entry::Sent {
            vehicle: 1,
            note: Some(Note::Arm {
                arm: true,
                force: false,
            }),
        },
        Entry::Sent {
            vehicle: 1,
            note: Some(Note::SetMode(4)),
        },
        Entry::Applied {
            vehicle: 1,
            step: 77,
        },
        Entry::Read {
            step: 78,
            requests: 3,
        },
        Entry::Emitted {
            vehicle: 1,
            step: 79,
        },
        Entry::End { step: 1000 },
    ]
}

fn bytes(es: &[Entry]) -> Vec<u8> {
    let mut b = MAGIC.to_vec();
    es.iter().for_each(|e| encode(e, &mut b));
    b
}

#[test]
fn every_kind_of_record_reads_back_as_written() {
    let j = read(&bytes(&all())).expect("a journal");
    assert_eq!(j.entries, all());
    assert_eq!(j.cut, None);
}

#[test]
fn a_cut_or_altered_tail_stops_the_reading_at_the_last_whole_record() {
    let b = bytes(&all());
    let whole = bytes(&all()[..13]).len();
    let j = read(&b[..b.len() - 3]).expect("a journal");
    assert_eq!(j.entries, all()[..13].to_vec());
    let cut = j.cut.expect("cut");
    assert_eq!((cut.offset, cut.records), (whole, 13));
    let mut altered = b.clone();
    let n = altered.len();
    altered[n - 6] ^= 0x40;
    let j = read(&altered).expect("a journal");
    assert_eq!(j.entries.len(), 13);
    assert!(j.cut.expect("cut").why.contains("check"));
    assert!(read(b"hello").is_err());
}
