//! A JSON writer into a fixed buffer (serde), printing every `f64` as the
//! nearest `f32` in its shortest round-trip form (ryu's `f32` path).
//!
//! Why not serde-json-core: it formats `f64` with ryu's `f64` tables
//! (11 KB) and `serialize_f64` (4.8 KB), 10 % of the firmware's flash
//! (issue 20). The metrics are `f64` on both sides, but they are computed
//! from `f32` per-sample state: an `f32`'s 24-bit significand (relative
//! 2⁻²⁴ ≈ 6e-8) is far inside `scripts/mcu_compare.py`'s 1e-4 relative
//! tolerance and below every metric's printed resolution, so the check
//! stays as strict as it was. Non-finite numbers are `null`, as
//! `serde_json` writes them on the host; a finite `f64` beyond `f32`'s
//! range (none of the metrics) would print `null` and fail the comparison
//! rather than pass silently.

use serde::ser::{self, Impossible, Serialize};

/// The buffer is full (or a value JSON cannot hold was given).
#[derive(Debug)]
pub struct Error;

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("JSON line does not fit")
    }
}

impl ser::StdError for Error {}

impl ser::Error for Error {
    fn custom<T: core::fmt::Display>(_: T) -> Self {
        Error
    }
}

pub struct Json<'a> {
    buf: &'a mut [u8],
    n: usize,
    /// Whether the next element of the innermost object or array is its first.
    first: bool,
}

/// Serialises `value` into `buf`; the bytes written.
pub fn to_slice<T: Serialize>(value: &T, buf: &mut [u8]) -> Result<usize, Error> {
    let mut j = Json {
        buf,
        n: 0,
        first: true,
    };
    value.serialize(&mut j)?;
    Ok(j.n)
}

// The helpers out of line: every field of every struct serialised would
// otherwise inline its own copy of the key's escaping and the number's
// formatting (issue 18: 5 copies of `serialize_field`, 3.1 KB).
impl Json<'_> {
    fn push(&mut self, b: u8) -> Result<(), Error> {
        let slot = self.buf.get_mut(self.n).ok_or(Error)?;
        *slot = b;
        self.n += 1;
        Ok(())
    }
    #[inline(never)]
    fn bytes(&mut self, s: &[u8]) -> Result<(), Error> {
        let end = self.n.checked_add(s.len()).ok_or(Error)?;
        self.buf
            .get_mut(self.n..end)
            .ok_or(Error)?
            .copy_from_slice(s);
        self.n = end;
        Ok(())
    }
    #[inline(never)]
    fn string(&mut self, s: &str) -> Result<(), Error> {
        self.push(b'"')?;
        for &b in s.as_bytes() {
            match b {
                b'"' | b'\\' => {
                    self.push(b'\\')?;
                    self.push(b)?;
                }
                // Keys and enum names only: no control characters.
                0..=0x1f => return Err(Error),
                _ => self.push(b)?,
            }
        }
        self.push(b'"')
    }
    /// `,` unless first, then `"key":`.
    #[inline(never)]
    fn key(&mut self, key: &str) -> Result<(), Error> {
        self.separator()?;
        self.string(key)?;
        self.push(b':')
    }
    fn separator(&mut self) -> Result<(), Error> {
        if self.first {
            self.first = false;
            Ok(())
        } else {
            self.push(b',')
        }
    }
    #[inline(never)]
    fn integer(&mut self, v: u64, negative: bool) -> Result<(), Error> {
        let mut digits = [0u8; 20];
        let mut i = digits.len();
        let mut v = v;
        loop {
            i -= 1;
            digits[i] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        if negative {
            self.push(b'-')?;
        }
        self.bytes(&digits[i..])
    }
    #[inline(never)]
    fn float(&mut self, v: f32) -> Result<(), Error> {
        if v.is_finite() {
            let mut b = ryu::Buffer::new();
            self.bytes(b.format_finite(v).as_bytes())
        } else {
            self.bytes(b"null")
        }
    }
}

impl<'a, 'b> ser::Serializer for &'a mut Json<'b> {
    type Ok = ();
    type Error = Error;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Impossible<(), Error>;
    type SerializeTupleVariant = Impossible<(), Error>;
    type SerializeMap = Impossible<(), Error>;
    type SerializeStruct = Self;
    type SerializeStructVariant = Impossible<(), Error>;

    fn serialize_bool(self, v: bool) -> Result<(), Error> {
        self.bytes(if v { b"true" } else { b"false" })
    }
    fn serialize_i8(self, v: i8) -> Result<(), Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_i16(self, v: i16) -> Result<(), Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_i32(self, v: i32) -> Result<(), Error> {
        self.serialize_i64(v.into())
    }
    fn serialize_i64(self, v: i64) -> Result<(), Error> {
        self.integer(v.unsigned_abs(), v < 0)
    }
    fn serialize_u8(self, v: u8) -> Result<(), Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_u16(self, v: u16) -> Result<(), Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_u32(self, v: u32) -> Result<(), Error> {
        self.serialize_u64(v.into())
    }
    fn serialize_u64(self, v: u64) -> Result<(), Error> {
        self.integer(v, false)
    }
    fn serialize_f32(self, v: f32) -> Result<(), Error> {
        self.float(v)
    }
    fn serialize_f64(self, v: f64) -> Result<(), Error> {
        self.float(v as f32)
    }
    fn serialize_char(self, _: char) -> Result<(), Error> {
        Err(Error)
    }
    fn collect_str<T: ?Sized + core::fmt::Display>(self, _: &T) -> Result<(), Error> {
        Err(Error)
    }
    fn serialize_str(self, v: &str) -> Result<(), Error> {
        self.string(v)
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), Error> {
        Err(Error)
    }
    fn serialize_none(self) -> Result<(), Error> {
        self.bytes(b"null")
    }
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> Result<(), Error> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Error> {
        self.bytes(b"null")
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Error> {
        self.bytes(b"null")
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
    ) -> Result<(), Error> {
        self.string(variant)
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), Error> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), Error> {
        Err(Error)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self, Error> {
        self.push(b'[')?;
        self.first = true;
        Ok(self)
    }
    fn serialize_tuple(self, len: usize) -> Result<Self, Error> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, Error> {
        Err(Error)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, Error> {
        Err(Error)
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, Error> {
        Err(Error)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Error> {
        self.push(b'{')?;
        self.first = true;
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, Error> {
        Err(Error)
    }
}

impl ser::SerializeSeq for &mut Json<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Error> {
        self.separator()?;
        v.serialize(&mut **self)?;
        // The element's own brackets reset `first`; the next one follows it.
        self.first = false;
        Ok(())
    }
    fn end(self) -> Result<(), Error> {
        self.first = false;
        self.push(b']')
    }
}

impl ser::SerializeTuple for &mut Json<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), Error> {
        ser::SerializeSeq::serialize_element(self, v)
    }
    fn end(self) -> Result<(), Error> {
        ser::SerializeSeq::end(self)
    }
}

impl ser::SerializeStruct for &mut Json<'_> {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Error> {
        self.key(key)?;
        v.serialize(&mut **self)?;
        self.first = false;
        Ok(())
    }
    fn end(self) -> Result<(), Error> {
        self.first = false;
        self.push(b'}')
    }
}
