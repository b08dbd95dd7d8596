//! A small little-endian binary encoding for restart files: every value is written exactly
//! (f64 by its bits, so NaN and -0.0 survive), and every read is checked against the end of
//! the buffer, so a truncated file is an error, never a panic.

use crate::material::SymTensor;
use glam::DVec2;

/// A value that can be written to and read back from a restart file bit for bit.
pub trait Persist: Sized {
    /// Appends the value.
    fn put(&self, b: &mut Vec<u8>);
    /// Reads the value back.
    fn get(d: &mut Dec) -> Result<Self, String>;
}

/// A reader over a byte slice.
pub struct Dec<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Dec<'a> {
    /// A reader at the start of `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        Dec { bytes, at: 0 }
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        match end {
            Some(e) => {
                let s = &self.bytes[self.at..e];
                self.at = e;
                Ok(s)
            }
            None => Err(format!(
                "truncated: {n} bytes wanted at offset {} of {}",
                self.at,
                self.bytes.len()
            )),
        }
    }

    /// True when every byte has been read.
    pub fn is_done(&self) -> bool {
        self.at == self.bytes.len()
    }

    /// Reads one value.
    pub fn get<T: Persist>(&mut self) -> Result<T, String> {
        T::get(self)
    }
}

macro_rules! persist_number {
    ($($t:ty),*) => {$(
        impl Persist for $t {
            fn put(&self, b: &mut Vec<u8>) {
                b.extend_from_slice(&self.to_le_bytes());
            }
            fn get(d: &mut Dec) -> Result<Self, String> {
                let s = d.take(std::mem::size_of::<$t>())?;
                Ok(<$t>::from_le_bytes(s.try_into().expect("sized slice")))
            }
        }
    )*};
}
persist_number!(u8, u16, u32, u64, f64);

impl Persist for bool {
    fn put(&self, b: &mut Vec<u8>) {
        b.push(*self as u8);
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        match u8::get(d)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(format!("bad boolean byte {v}")),
        }
    }
}

impl Persist for usize {
    fn put(&self, b: &mut Vec<u8>) {
        (*self as u64).put(b);
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        usize::try_from(u64::get(d)?).map_err(|e| e.to_string())
    }
}

impl Persist for DVec2 {
    fn put(&self, b: &mut Vec<u8>) {
        self.x.put(b);
        self.y.put(b);
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        Ok(DVec2::new(d.get()?, d.get()?))
    }
}

impl Persist for SymTensor {
    fn put(&self, b: &mut Vec<u8>) {
        for v in [self.rr, self.zz, self.rz, self.tt] {
            v.put(b);
        }
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        Ok(SymTensor {
            rr: d.get()?,
            zz: d.get()?,
            rz: d.get()?,
            tt: d.get()?,
        })
    }
}

impl<const N: usize> Persist for [f64; N] {
    fn put(&self, b: &mut Vec<u8>) {
        for v in self {
            v.put(b);
        }
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        let mut a = [0.0; N];
        for v in a.iter_mut() {
            *v = d.get()?;
        }
        Ok(a)
    }
}

impl<A: Persist, B: Persist> Persist for (A, B) {
    fn put(&self, b: &mut Vec<u8>) {
        self.0.put(b);
        self.1.put(b);
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        Ok((d.get()?, d.get()?))
    }
}

impl<A: Persist, B: Persist, C: Persist> Persist for (A, B, C) {
    fn put(&self, b: &mut Vec<u8>) {
        self.0.put(b);
        self.1.put(b);
        self.2.put(b);
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        Ok((d.get()?, d.get()?, d.get()?))
    }
}

impl<T: Persist> Persist for Option<T> {
    fn put(&self, b: &mut Vec<u8>) {
        self.is_some().put(b);
        if let Some(v) = self {
            v.put(b);
        }
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        Ok(if d.get::<bool>()? {
            Some(d.get()?)
        } else {
            None
        })
    }
}

impl<T: Persist> Persist for Vec<T> {
    fn put(&self, b: &mut Vec<u8>) {
        self.as_slice().len().put(b);
        for v in self {
            v.put(b);
        }
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        let n: usize = d.get()?;
        // a corrupt length must not allocate without bound: every element takes >= 1 byte
        if n > d.bytes.len() - d.at {
            return Err(format!("bad length {n} at offset {}", d.at));
        }
        (0..n).map(|_| d.get()).collect()
    }
}

impl Persist for String {
    fn put(&self, b: &mut Vec<u8>) {
        self.len().put(b);
        b.extend_from_slice(self.as_bytes());
    }
    fn get(d: &mut Dec) -> Result<Self, String> {
        let n: usize = d.get()?;
        String::from_utf8(d.take(n)?.to_vec()).map_err(|e| e.to_string())
    }
}

/// Writes a slice as a Vec (length, then elements).
pub fn put_slice<T: Persist>(s: &[T], b: &mut Vec<u8>) {
    s.len().put(b);
    for v in s {
        v.put(b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Sample = (Vec<(f64, Vec<f64>)>, Option<String>, SymTensor);

    #[test]
    fn values_round_trip_bit_for_bit_and_truncation_is_an_error() {
        let v: Sample = (
            vec![(f64::NAN, vec![-0.0, 1e-300]), (3.0, vec![])],
            Some("case".into()),
            SymTensor {
                rr: 1.0,
                zz: -2.0,
                rz: 3.5,
                tt: f64::INFINITY,
            },
        );
        let mut b = Vec::new();
        v.put(&mut b);
        let back: Sample = Dec::new(&b).get().unwrap();
        let mut b2 = Vec::new();
        back.put(&mut b2);
        assert_eq!(b, b2);
        for cut in 0..b.len() {
            assert!(Dec::new(&b[..cut]).get::<Sample>().is_err());
        }
    }
}
