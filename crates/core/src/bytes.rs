//! Pointer-free little-endian byte images of plain numbers (state serialization). No I/O.

/// Appends numbers to a byte vector.
pub struct ByteWriter<'a>(pub &'a mut Vec<u8>);

impl ByteWriter<'_> {
    pub fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bool(&mut self, v: bool) {
        self.u64(v as u64);
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.f64(x);
        }
    }
}

/// Reads numbers back, with bounds and consistency checks.
pub struct ByteReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> ByteReader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        ByteReader { buf, pos: 0 }
    }
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    fn take8(&mut self) -> Result<[u8; 8], String> {
        if self.remaining() < 8 {
            return Err(format!("truncated at byte {} of {}", self.pos, self.buf.len()));
        }
        let mut b = [0u8; 8];
        b.copy_from_slice(&self.buf[self.pos..self.pos + 8]);
        self.pos += 8;
        Ok(b)
    }
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take8()?))
    }
    /// A finite f64 (NaN/Inf in a state image means corruption).
    pub fn finite(&mut self) -> Result<f64, String> {
        let at = self.pos;
        let v = self.f64()?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("non-finite number at byte {at}"))
        }
    }
    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take8()?))
    }
    pub fn bool(&mut self) -> Result<bool, String> {
        match self.u64()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(format!("bad boolean {v} at byte {}", self.pos - 8)),
        }
    }
    /// A vector whose length must equal `dst.len()`.
    pub fn f64s_into(&mut self, dst: &mut [f64]) -> Result<(), String> {
        let n = self.u64()?;
        if n != dst.len() as u64 {
            return Err(format!("vector of length {n} where {} was expected", dst.len()));
        }
        for x in dst.iter_mut() {
            *x = self.finite()?;
        }
        Ok(())
    }
}
