//! The MAVLink parameter protocol over a component's table, written once for every component.
//!
//! * PARAM_REQUEST_LIST -> one PARAM_VALUE per parameter, in index order;
//! * PARAM_REQUEST_READ -> the PARAM_VALUE of `param_index`, or of `param_id` when the index is
//!   -1; nothing for an index out of range or an unknown name;
//! * PARAM_SET -> the table's setter decides: taken, the PARAM_VALUE with the new value;
//!   refused, a STATUSTEXT (warning) with the setter's reason, then the PARAM_VALUE with the
//!   unchanged value; an unknown name has no PARAM_VALUE to answer with (the component may say
//!   so, see [`SetOutcome::Unknown`]).
//!
//! Every value is sent as `MAV_PARAM_TYPE_REAL32` (the table holds `f64`; the wire carries
//! `f32`). The table validates what it takes; NaN and out-of-range values are its to refuse.

use crate::dialect::{MavMessage, MavParamType, MavSeverity, PARAM_SET_DATA, PARAM_VALUE_DATA};
use crate::out::{statustext, text_of};

/// A component's parameters: names in index order, a getter and a validated setter.
pub trait ParamTable {
    /// The names in index order (at most 16 bytes each).
    fn names(&self) -> &'static [&'static str];
    /// The value of parameter `i` (`i < names().len()`).
    fn get(&self, i: usize) -> f64;
    /// Sets parameter `i` to `value`, or says why not (read-only, invalid); a refusal changes
    /// nothing.
    fn set(&mut self, i: usize, value: f64) -> Result<(), String>;
}

/// What a PARAM_SET did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SetOutcome {
    /// No parameter has that name.
    Unknown(String),
    /// Parameter `.0` took the value.
    Taken(usize),
    /// Parameter `.0` refused it, for the reason `.1`.
    Refused(usize, String),
}

/// The answer to a parameter message.
#[derive(Debug, Clone, PartialEq)]
pub enum Answer {
    /// A read (PARAM_REQUEST_LIST / PARAM_REQUEST_READ): the PARAM_VALUEs to send.
    Read(Vec<MavMessage>),
    /// A PARAM_SET, applied to the table or refused by it.
    Set(SetOutcome),
}

/// The index of `name`.
pub fn index_of<T: ParamTable + ?Sized>(table: &T, name: &str) -> Option<usize> {
    table.names().iter().position(|&n| n == name)
}

/// The PARAM_VALUE of parameter `i`.
pub fn value<T: ParamTable + ?Sized>(table: &T, i: usize) -> MavMessage {
    let names = table.names();
    MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: table.get(i) as f32,
        param_count: names.len() as u16,
        param_index: i as u16,
        param_id: names[i].into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

/// The answer to `msg` if it is a parameter message (the table changed if it was a PARAM_SET
/// that was [`SetOutcome::Taken`]); `None` for any other message.
pub fn answer<T: ParamTable + ?Sized>(table: &mut T, msg: &MavMessage) -> Option<Answer> {
    match msg {
        MavMessage::PARAM_REQUEST_LIST(_) => Some(Answer::Read(
            (0..table.names().len()).map(|i| value(table, i)).collect(),
        )),
        MavMessage::PARAM_REQUEST_READ(r) => {
            let i = if r.param_index >= 0 {
                Some(r.param_index as usize).filter(|&i| i < table.names().len())
            } else {
                index_of(table, &text_of(&r.param_id[..]))
            };
            Some(Answer::Read(
                i.map(|i| value(table, i)).into_iter().collect(),
            ))
        }
        MavMessage::PARAM_SET(s) => {
            let name = text_of(&s.param_id[..]);
            Some(Answer::Set(match index_of(table, &name) {
                None => SetOutcome::Unknown(name),
                Some(i) => match table.set(i, s.param_value as f64) {
                    Ok(()) => SetOutcome::Taken(i),
                    Err(why) => SetOutcome::Refused(i, why),
                },
            }))
        }
        _ => None,
    }
}

/// The messages that answer a PARAM_SET's `outcome` (none for an unknown name).
pub fn replies<T: ParamTable + ?Sized>(table: &T, outcome: &SetOutcome) -> Vec<MavMessage> {
    match outcome {
        SetOutcome::Unknown(_) => Vec::new(),
        SetOutcome::Taken(i) => vec![value(table, *i)],
        SetOutcome::Refused(i, why) => vec![
            statustext(MavSeverity::MAV_SEVERITY_WARNING, why),
            value(table, *i),
        ],
    }
}

/// Every message answering `msg`: [`answer`] then, for a set, [`replies`] (none for a message
/// that is not a parameter message, or a set of an unknown name).
pub fn respond<T: ParamTable + ?Sized>(table: &mut T, msg: &MavMessage) -> Vec<MavMessage> {
    match answer(table, msg) {
        Some(Answer::Read(values)) => values,
        Some(Answer::Set(outcome)) => replies(table, &outcome),
        None => Vec::new(),
    }
}

/// The answer to a PARAM_SET that is not obeyed at all (its sender may not write): the named
/// parameter's unchanged value, none if the name is unknown.
pub fn unchanged<T: ParamTable + ?Sized>(table: &T, s: &PARAM_SET_DATA) -> Option<MavMessage> {
    index_of(table, &text_of(&s.param_id[..])).map(|i| value(table, i))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dialect::{PARAM_REQUEST_LIST_DATA, PARAM_REQUEST_READ_DATA};

    /// `A` writable in [0, 10], `B` read-only.
    struct Two {
        a: f64,
    }

    impl ParamTable for Two {
        fn names(&self) -> &'static [&'static str] {
            &["A", "B"]
        }
        fn get(&self, i: usize) -> f64 {
            [self.a, 2.5][i]
        }
        fn set(&mut self, i: usize, value: f64) -> Result<(), String> {
            match i {
                0 if (0.0..=10.0).contains(&value) => {
                    self.a = value;
                    Ok(())
                }
                0 => Err("A must be in [0, 10]".into()),
                _ => Err("B is read-only".into()),
            }
        }
    }

    fn values(msgs: &[MavMessage]) -> Vec<(String, u16, f32)> {
        msgs.iter()
            .filter_map(|m| match m {
                MavMessage::PARAM_VALUE(p) => {
                    Some((text_of(&p.param_id[..]), p.param_index, p.param_value))
                }
                _ => None,
            })
            .collect()
    }

    fn read(index: i16, name: &str) -> MavMessage {
        MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: index,
            param_id: name.into(),
            ..Default::default()
        })
    }

    fn set(name: &str, v: f32) -> MavMessage {
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            param_id: name.into(),
            ..Default::default()
        })
    }

    #[test]
    fn reads_list_every_parameter_and_find_one_by_index_or_name() {
        let mut t = Two { a: 1.0 };
        let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA::default());
        let Some(Answer::Read(all)) = answer(&mut t, &list) else {
            panic!("a list is a read")
        };
        assert_eq!(
            values(&all),
            vec![("A".into(), 0, 1.0), ("B".into(), 1, 2.5)]
        );
        let one = |t: &mut Two, m| match answer(t, &m) {
            Some(Answer::Read(v)) => values(&v),
            other => panic!("{other:?}"),
        };
        assert_eq!(one(&mut t, read(1, "")), vec![("B".into(), 1, 2.5)]);
        // The index wins over the name unless it is -1.
        assert_eq!(one(&mut t, read(0, "B")), vec![("A".into(), 0, 1.0)]);
        assert_eq!(one(&mut t, read(-1, "B")), vec![("B".into(), 1, 2.5)]);
        assert!(one(&mut t, read(2, "")).is_empty());
        assert!(one(&mut t, read(-1, "C")).is_empty());
    }

    #[test]
    fn a_set_is_taken_or_refused_with_the_setters_reason() {
        let mut t = Two { a: 1.0 };
        let outcome = |t: &mut Two, m| match answer(t, &m) {
            Some(Answer::Set(o)) => o,
            other => panic!("{other:?}"),
        };
        let o = outcome(&mut t, set("A", 4.0));
        assert_eq!(o, SetOutcome::Taken(0));
        assert_eq!(values(&replies(&t, &o)), vec![("A".into(), 0, 4.0)]);

        let o = outcome(&mut t, set("A", 11.0));
        assert_eq!(o, SetOutcome::Refused(0, "A must be in [0, 10]".into()));
        let r = replies(&t, &o);
        assert!(matches!(&r[0], MavMessage::STATUSTEXT(s)
            if text_of(&s.text[..]) == "A must be in [0, 10]"));
        assert_eq!(
            values(&r),
            vec![("A".into(), 0, 4.0)],
            "the unchanged value"
        );

        let o = outcome(&mut t, set("B", 1.0));
        assert!(matches!(o, SetOutcome::Refused(1, _)));
        let o = outcome(&mut t, set("C", 1.0));
        assert_eq!(o, SetOutcome::Unknown("C".into()));
        assert!(replies(&t, &o).is_empty());
        assert_eq!(t.a, 4.0);
        assert_eq!(
            values(&respond(&mut t, &set("A", 5.0))),
            vec![("A".into(), 0, 5.0)]
        );
        assert!(respond(&mut t, &set("C", 1.0)).is_empty());
    }

    #[test]
    fn an_unobeyed_set_is_answered_with_the_unchanged_value() {
        let t = Two { a: 1.0 };
        let MavMessage::PARAM_SET(s) = set("A", 9.0) else {
            unreachable!()
        };
        assert_eq!(
            values(&unchanged(&t, &s).into_iter().collect::<Vec<_>>()),
            vec![("A".into(), 0, 1.0)]
        );
        let MavMessage::PARAM_SET(s) = set("C", 9.0) else {
            unreachable!()
        };
        assert!(unchanged(&t, &s).is_none());
        assert!(answer(
            &mut Two { a: 0.0 },
            &MavMessage::HEARTBEAT(Default::default())
        )
        .is_none());
    }
}
