//! A walk over a parquet footer's Thrift compact encoding, run before the parquet crate
//! decodes it. The crate sizes a vector from a list's claimed length before reading any
//! item (a 24-byte file claiming 2³¹ schema elements asked for 25 GB and aborted), and
//! skips a list of unknown booleans without consuming a byte per item (2³¹ turns of a loop
//! for nothing). Every item takes at least one byte, so a list, map or string claiming more
//! items than bytes remain is refused here, and the walk is linear in the footer's size.

/// Nesting deeper than this is refused (the parquet crate's own skip limit).
const MAX_DEPTH: u32 = 64;

/// `Err` names what is wrong and at which byte.
pub(crate) fn check(footer: &[u8]) -> Result<(), String> {
    let mut walk = Walk { buf: footer, at: 0 };
    walk.fields(0)?;
    Ok(())
}

struct Walk<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Walk<'_> {
    fn remaining(&self) -> usize {
        self.buf.len() - self.at
    }

    fn fail<T>(&self, what: &str) -> Result<T, String> {
        Err(format!("footer byte {}: {what}", self.at))
    }

    fn byte(&mut self) -> Result<u8, String> {
        let Some(&b) = self.buf.get(self.at) else { return self.fail("ends inside a value") };
        self.at += 1;
        Ok(b)
    }

    fn varint(&mut self) -> Result<u64, String> {
        let mut value = 0u64;
        for shift in (0..70).step_by(7) {
            let b = self.byte()?;
            value |= u64::from(b & 0x7f).checked_shl(shift).unwrap_or(0);
            if b & 0x80 == 0 {
                return Ok(value);
            }
        }
        self.fail("a varint longer than 10 bytes")
    }

    /// A length claim of `n` items, each at least one byte.
    fn claim(&self, n: u64, what: &str) -> Result<usize, String> {
        match usize::try_from(n) {
            Ok(n) if n <= self.remaining() => Ok(n),
            _ => self.fail(&format!("{what} of {n} items in the {} bytes left", self.remaining())),
        }
    }

    /// A struct's fields up to its stop byte.
    fn fields(&mut self, depth: u32) -> Result<(), String> {
        loop {
            let header = self.byte()?;
            if header == 0 {
                return Ok(());
            }
            if header >> 4 == 0 {
                self.varint()?; // a field id given in full
            }
            match header & 0x0f {
                1 | 2 => {} // a boolean field: its value is its type
                ty => self.value(ty, depth)?,
            }
        }
    }

    fn value(&mut self, ty: u8, depth: u32) -> Result<(), String> {
        if depth >= MAX_DEPTH {
            return self.fail(&format!("nested deeper than {MAX_DEPTH}"));
        }
        match ty {
            1..=3 => self.byte().map(drop), // a byte, or a boolean inside a list
            4..=6 => self.varint().map(drop),
            7 => self.skip(8),
            8 => {
                let n = self.varint()?;
                let n = self.claim(n, "a string")?;
                self.skip(n)
            }
            9 | 10 => {
                let header = self.byte()?;
                let n = match header >> 4 {
                    15 => self.varint()?,
                    n => u64::from(n),
                };
                let n = self.claim(n, "a list")?;
                let item = header & 0x0f;
                if n > 0 && item == 0 {
                    return self.fail("a list of items of type 0");
                }
                (0..n).try_for_each(|_| self.value(item, depth + 1))
            }
            11 => {
                let n = self.varint()?;
                let n = self.claim(n, "a map")?;
                if n == 0 {
                    return Ok(());
                }
                let types = self.byte()?;
                let (key, value) = (types >> 4, types & 0x0f);
                if key == 0 || value == 0 {
                    return self.fail("a map of items of type 0");
                }
                (0..n).try_for_each(|_| {
                    self.value(key, depth + 1)?;
                    self.value(value, depth + 1)
                })
            }
            12 => self.fields(depth + 1),
            other => self.fail(&format!("unknown type {other}")),
        }
    }

    fn skip(&mut self, n: usize) -> Result<(), String> {
        if n > self.remaining() {
            return self.fail("ends inside a value");
        }
        self.at += n;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::check;

    #[test]
    fn claims_beyond_the_bytes_are_refused() {
        // field 1, a list of structs claiming 2^31-1 items, in 7 bytes.
        let huge = [0x19, 0xfc, 0xff, 0xff, 0xff, 0xff, 0x07];
        let e = check(&huge).unwrap_err();
        assert!(e.contains("a list of 2147483647 items"), "{e}");
        // field 1, a list of 3 booleans, 3 bytes, then stop: fine.
        assert_eq!(check(&[0x19, 0x31, 1, 2, 1, 0]), Ok(()));
        // the same claiming 4 booleans with 3 bytes left.
        assert!(check(&[0x19, 0x41, 1, 2, 1]).is_err());
        // a string longer than what is left.
        assert!(check(&[0x18, 0x7f, b'a']).unwrap_err().contains("a string of 127 items"));
        // nesting: structs inside structs, 100 deep.
        let mut deep = vec![0x1c; 100];
        deep.extend(vec![0; 101]);
        assert!(check(&deep).unwrap_err().contains("nested deeper"));
        assert!(check(&[0x1c]).unwrap_err().contains("ends inside"));
    }
}
