//! The serialized FMU state: a versioned, self-describing byte format.
//!
//! Layout (little endian): magic `b"FMI2STAT"`, format version `u16`, GUID (`u16` length + UTF-8),
//! field count `u32`, then each field as name (`u8` length + UTF-8), type tag `u8`, value; last an
//! FNV-1a 64 checksum of everything before it. Every field carries its name and type, so a state
//! written by one build is either read back exactly or refused with a message naming the field —
//! never reinterpreted as raw memory.

use std::fmt;

const MAGIC: &[u8; 8] = b"FMI2STAT";
/// Bump when the layout above changes.
pub const FORMAT_VERSION: u16 = 1;

const TAG_F64: u8 = 1;
const TAG_I64: u8 = 2;
const TAG_BOOL: u8 = 3;
const TAG_F64S: u8 = 4;

/// Why a serialized state was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct StateError(pub String);

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Collects named fields; `finish` produces the bytes.
#[derive(Debug, Default)]
pub struct StateWriter {
    body: Vec<u8>,
    count: u32,
}

impl StateWriter {
    pub fn new() -> Self {
        Self::default()
    }

    fn head(&mut self, name: &str, tag: u8) {
        debug_assert!(name.len() < 256, "field name too long");
        self.body.push(name.len() as u8);
        self.body.extend_from_slice(name.as_bytes());
        self.body.push(tag);
        self.count += 1;
    }

    pub fn f64(&mut self, name: &str, v: f64) {
        self.head(name, TAG_F64);
        self.body.extend_from_slice(&v.to_bits().to_le_bytes());
    }

    pub fn i64(&mut self, name: &str, v: i64) {
        self.head(name, TAG_I64);
        self.body.extend_from_slice(&v.to_le_bytes());
    }

    pub fn bool(&mut self, name: &str, v: bool) {
        self.head(name, TAG_BOOL);
        self.body.push(v as u8);
    }

    pub fn f64s(&mut self, name: &str, v: &[f64]) {
        self.head(name, TAG_F64S);
        self.body.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for x in v {
            self.body.extend_from_slice(&x.to_bits().to_le_bytes());
        }
    }

    /// The complete serialized state for a model with this GUID.
    pub fn finish(&self, guid: &str) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.body.len() + guid.len() + 32);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
        out.extend_from_slice(guid.as_bytes());
        out.extend_from_slice(&self.count.to_le_bytes());
        out.extend_from_slice(&self.body);
        let sum = fnv1a(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }
}

/// Reads fields back in order, checking each name and type.
#[derive(Debug)]
pub struct StateReader<'a> {
    buf: &'a [u8],
    pos: usize,
    remaining: u32,
}

impl<'a> StateReader<'a> {
    /// Checks magic, version, GUID and checksum before any field is read.
    pub fn open(bytes: &'a [u8], guid: &str) -> Result<Self, StateError> {
        let err = |m: &str| Err(StateError(m.to_string()));
        if bytes.len() < MAGIC.len() + 2 + 2 + 4 + 8 {
            return err("serialized state too short");
        }
        if &bytes[..8] != MAGIC {
            return err("not a serialized FMU state of this exporter (bad magic)");
        }
        let (data, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(data) != u64::from_le_bytes(sum.try_into().expect("8 bytes")) {
            return err("serialized state is corrupt (checksum mismatch)");
        }
        let mut r = StateReader {
            buf: data,
            pos: 8,
            remaining: 0,
        };
        let version = u16::from_le_bytes(r.take::<2>()?);
        if version != FORMAT_VERSION {
            return Err(StateError(format!(
                "serialized state has format version {version}, this FMU reads version {FORMAT_VERSION}"
            )));
        }
        let glen = u16::from_le_bytes(r.take::<2>()?) as usize;
        let g = r.bytes(glen)?;
        if g != guid.as_bytes() {
            return Err(StateError(format!(
                "serialized state belongs to GUID '{}', this FMU is '{guid}'",
                String::from_utf8_lossy(g)
            )));
        }
        r.remaining = u32::from_le_bytes(r.take::<4>()?);
        Ok(r)
    }

    fn bytes(&mut self, n: usize) -> Result<&'a [u8], StateError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| StateError("serialized state truncated".into()))?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], StateError> {
        Ok(self.bytes(N)?.try_into().expect("length checked"))
    }

    fn head(&mut self, name: &str, tag: u8) -> Result<(), StateError> {
        if self.remaining == 0 {
            return Err(StateError(format!(
                "serialized state ends before field '{name}'"
            )));
        }
        self.remaining -= 1;
        let n = self.take::<1>()?[0] as usize;
        let found = self.bytes(n)?;
        if found != name.as_bytes() {
            return Err(StateError(format!(
                "serialized state has field '{}' where '{name}' was expected",
                String::from_utf8_lossy(found)
            )));
        }
        let t = self.take::<1>()?[0];
        if t != tag {
            return Err(StateError(format!(
                "serialized field '{name}' has type tag {t}, expected {tag}"
            )));
        }
        Ok(())
    }

    pub fn f64(&mut self, name: &str) -> Result<f64, StateError> {
        self.head(name, TAG_F64)?;
        Ok(f64::from_bits(u64::from_le_bytes(self.take::<8>()?)))
    }

    pub fn i64(&mut self, name: &str) -> Result<i64, StateError> {
        self.head(name, TAG_I64)?;
        Ok(i64::from_le_bytes(self.take::<8>()?))
    }

    pub fn bool(&mut self, name: &str) -> Result<bool, StateError> {
        self.head(name, TAG_BOOL)?;
        match self.take::<1>()?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(StateError(format!(
                "serialized field '{name}' holds {b}, not a boolean"
            ))),
        }
    }

    /// Reads an array whose length must equal `out.len()`.
    pub fn f64s_into(&mut self, name: &str, out: &mut [f64]) -> Result<(), StateError> {
        self.head(name, TAG_F64S)?;
        let n = u32::from_le_bytes(self.take::<4>()?) as usize;
        if n != out.len() {
            return Err(StateError(format!(
                "serialized field '{name}' has {n} values, expected {}",
                out.len()
            )));
        }
        for o in out.iter_mut() {
            *o = f64::from_bits(u64::from_le_bytes(self.take::<8>()?));
        }
        Ok(())
    }

    /// Reads an array of any length.
    pub fn f64s(&mut self, name: &str) -> Result<Vec<f64>, StateError> {
        self.head(name, TAG_F64S)?;
        let n = u32::from_le_bytes(self.take::<4>()?) as usize;
        if n > self.buf.len() / 8 {
            return Err(StateError(format!("serialized field '{name}' truncated")));
        }
        (0..n)
            .map(|_| Ok(f64::from_bits(u64::from_le_bytes(self.take::<8>()?))))
            .collect()
    }

    /// Every field must have been consumed.
    pub fn close(self) -> Result<(), StateError> {
        if self.remaining != 0 || self.pos != self.buf.len() {
            return Err(StateError(format!(
                "serialized state has {} unread field(s)",
                self.remaining
            )));
        }
        Ok(())
    }
}

/// The phase of a binding's state machine as a serialized state records it.
pub trait StoredPhase: Copy + Sized {
    /// The field the phase is stored under: each binding its own, so a state serialized by
    /// one binding is refused by the other, naming the field.
    const FIELD: &'static str;
    /// The phase's code.
    fn code(self) -> i64;
    /// The phase of a code, if it names one a state may be restored into (not Error/Fatal).
    fn restorable(code: i64) -> Option<Self>;
}

/// An FMU state (`fmi2GetFMUstate`, `fmi3GetFMUState`): the model and the instance's clock and
/// phase, in the binding's own phase type `P`.
#[derive(Clone)]
pub struct Snapshot<M, P> {
    pub model: M,
    pub phase: P,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
}

impl<M: crate::model::Model, P: StoredPhase> Snapshot<M, P> {
    /// The state as bytes, in this module's format.
    pub fn serialize(&self) -> Vec<u8> {
        let mut w = StateWriter::new();
        w.i64(P::FIELD, self.phase.code());
        w.f64("time", self.time);
        w.f64("start_time", self.start_time);
        w.bool("stop_time_defined", self.stop_time.is_some());
        w.f64("stop_time", self.stop_time.unwrap_or(0.0));
        self.model.save(&mut w);
        w.finish(M::DESCRIPTION.guid)
    }

    /// A state from bytes [`Snapshot::serialize`] wrote for the same model, or why not.
    pub fn deserialize(bytes: &[u8]) -> Result<Self, StateError> {
        let mut r = StateReader::open(bytes, M::DESCRIPTION.guid)?;
        let code = r.i64(P::FIELD)?;
        let phase = P::restorable(code)
            .ok_or_else(|| StateError(format!("serialized state has invalid phase {code}")))?;
        let time = r.f64("time")?;
        let start_time = r.f64("start_time")?;
        let defined = r.bool("stop_time_defined")?;
        let stop = r.f64("stop_time")?;
        let mut model = M::new();
        model.restore(&mut r)?;
        r.close()?;
        Ok(Snapshot {
            model,
            phase,
            time,
            start_time,
            stop_time: defined.then_some(stop),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<u8> {
        let mut w = StateWriter::new();
        w.f64("time", 1.25);
        w.i64("mode", -3);
        w.bool("flag", true);
        w.f64s("x", &[1.0, f64::MIN_POSITIVE, -0.0]);
        w.finish("{guid}")
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let b = sample();
        let mut r = StateReader::open(&b, "{guid}").unwrap();
        assert_eq!(r.f64("time").unwrap(), 1.25);
        assert_eq!(r.i64("mode").unwrap(), -3);
        assert!(r.bool("flag").unwrap());
        let x = r.f64s("x").unwrap();
        assert_eq!(x[1].to_bits(), f64::MIN_POSITIVE.to_bits());
        assert_eq!(x[2].to_bits(), (-0.0f64).to_bits());
        r.close().unwrap();
    }

    #[test]
    fn layout_matches_the_documented_format() {
        let mut w = StateWriter::new();
        w.bool("b", false);
        let b = w.finish("g");
        // magic(8) version(2) guid len(2) 'g' count(4) | 1 'b' tag value | checksum(8)
        assert_eq!(&b[..8], b"FMI2STAT");
        assert_eq!(&b[8..10], &1u16.to_le_bytes());
        assert_eq!(&b[10..12], &1u16.to_le_bytes());
        assert_eq!(b[12], b'g');
        assert_eq!(&b[13..17], &1u32.to_le_bytes());
        assert_eq!(&b[17..21], &[1, b'b', TAG_BOOL, 0]);
        assert_eq!(b.len(), 21 + 8);
    }

    #[test]
    fn refuses_garbage_wrong_guid_corruption_and_misnamed_fields() {
        assert!(StateReader::open(b"garbage bytes here, quite long", "{guid}").is_err());
        assert!(StateReader::open(&[], "{guid}").is_err());
        let b = sample();
        let e = StateReader::open(&b, "{other}").unwrap_err();
        assert!(e.0.contains("GUID"), "{e}");
        let mut c = b.clone();
        c[20] ^= 0xff;
        assert!(
            StateReader::open(&c, "{guid}")
                .unwrap_err()
                .0
                .contains("checksum")
        );
        let mut r = StateReader::open(&b, "{guid}").unwrap();
        let e = r.f64("tim").unwrap_err();
        assert!(e.0.contains("'time'") && e.0.contains("'tim'"), "{e}");
        let mut r = StateReader::open(&b, "{guid}").unwrap();
        assert!(r.i64("time").unwrap_err().0.contains("type tag"));
        let r = StateReader::open(&b, "{guid}").unwrap();
        assert!(r.close().is_err());
    }
}
