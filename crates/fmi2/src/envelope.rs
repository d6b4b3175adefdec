//! Saved FMU states ([`FmuState`]) and the envelope of their serialized image, around the
//! model's payload. Pointer-free, little endian throughout:
//!
//! ```text
//!   magic          8 bytes  the model's STATE_MAGIC (touchdown: b"TOUCHDWN")
//!   version        u32      FORMAT_VERSION, the envelope's layout
//!   guid           u32 length + bytes (must equal the model's GUID)
//!   total size     u64      (whole image, checksum included)
//!   phase          u32      FMI state-machine state (one bit; a restorable one)
//!   payload version u32     the model's STATE_VERSION
//!   payload        u64 length + the bytes of FmuModel::serialize_state
//!   checksum       u64      `checksum` (word-wise, see there) of everything before it
//! ```
//!
//! A state is read back only by a build with the same model description (GUID), the same
//! envelope version and the same payload version; every field is checked.
use crate::{Context, FmuModel, Phase};

/// Version of the envelope's layout. 3: the generic envelope with the model's payload and its own
/// version (touchdown's states of version 2 had the same fields without the payload framing; 2:
/// word-wise checksum, 1: byte-wise FNV-1a).
pub const FORMAT_VERSION: u32 = 3;

/// Strings in an image are at most this long.
pub const MAX_STRING: usize = 1 << 16;

/// A saved FMU state (what an `fmi2FMUstate` points to): the phase and the model's payload, and
/// the serialized image once asked for.
#[repr(C)]
pub struct FmuState<M: FmuModel> {
    /// [`FmuState::MAGIC`] while the state lives (first, for the probe of `bodies`).
    pub(crate) magic: u64,
    pub(crate) phase: Phase,
    pub(crate) payload: M::State,
    /// Serialized image, valid when `image_valid` (filled by `fmi2SerializedFMUstateSize`).
    pub(crate) image: Vec<u8>,
    pub(crate) image_valid: bool,
}

impl<M: FmuModel> Default for FmuState<M> {
    fn default() -> Self {
        FmuState::new()
    }
}

impl<M: FmuModel> FmuState<M> {
    /// The magic number of a live saved state of model `M` (derived from its GUID).
    pub const MAGIC: u64 = crate::tag_of(M::GUID, 0x4644_5354_4154_4531); // "FMSTATE1"

    /// An empty state, filled by `fmi2GetFMUstate` or `fmi2DeSerializeFMUstate`.
    pub fn new() -> FmuState<M> {
        FmuState { magic: Self::MAGIC, phase: Phase::Instantiated, payload: M::State::default(), image: Vec::new(), image_valid: false }
    }
    /// The phase it was saved in.
    pub fn phase(&self) -> Phase {
        self.phase
    }
    /// The model's part.
    pub fn payload(&self) -> &M::State {
        &self.payload
    }
    /// The serialized image, if made since the state was last saved into.
    pub fn image(&self) -> Option<&[u8]> {
        self.image_valid.then_some(self.image.as_slice())
    }
}

/// Checksum of a state image: over 8-byte little-endian words (the tail zero-padded, the length
/// mixed into the seed), `h = rotl((h ^ w) * K, 31)`. For a fixed word each step is a bijection
/// of `h` (odd multiplier, rotation), so changing any one word, in particular flipping any single
/// bit, always changes the sum. Word-wise: 8x fewer dependent multiplications than byte-wise FNV-1a
/// (a 6.4 kB image: about 1 us instead of 8).
pub fn checksum(bytes: &[u8]) -> u64 {
    const K: u64 = 0x9e37_79b9_7f4a_7c15;
    let step = |h: u64, w: u64| (h ^ w).wrapping_mul(K).rotate_left(31);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ bytes.len() as u64;
    let mut words = bytes.chunks_exact(8);
    for c in &mut words {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        h = step(h, u64::from_le_bytes(w));
    }
    let rem = words.remainder();
    if !rem.is_empty() {
        let mut w = [0u8; 8];
        w[..rem.len()].copy_from_slice(rem);
        h = step(h, u64::from_le_bytes(w));
    }
    h
}

/// Append a string: u32 length + UTF-8.
pub fn put_str(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

/// Write the image of a state saved in `phase` with the model's `payload` into `out` (cleared
/// first; its allocation is reused).
pub(crate) fn encode<M: FmuModel>(model: &mut M, cx: &Context, phase: Phase, payload: &M::State, out: &mut Vec<u8>) -> Result<(), String> {
    out.clear();
    out.extend_from_slice(&M::STATE_MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    put_str(out, M::GUID);
    let size_at = out.len();
    out.extend_from_slice(&0u64.to_le_bytes());
    out.extend_from_slice(&phase.bit().to_le_bytes());
    out.extend_from_slice(&M::STATE_VERSION.to_le_bytes());
    let len_at = out.len();
    out.extend_from_slice(&0u64.to_le_bytes());
    model.serialize_state(cx, payload, out)?;
    let n = (out.len() - len_at - 8) as u64;
    out[len_at..len_at + 8].copy_from_slice(&n.to_le_bytes());
    let total = (out.len() + 8) as u64;
    out[size_at..size_at + 8].copy_from_slice(&total.to_le_bytes());
    let sum = checksum(out);
    out.extend_from_slice(&sum.to_le_bytes());
    Ok(())
}

/// Check an image's envelope: magic, version, GUID, size, checksum, phase, payload version and
/// length. The phase and the payload (borrowed from `bytes`).
pub fn decode<M: FmuModel>(bytes: &[u8]) -> Result<(Phase, &[u8]), String> {
    if bytes.is_empty() {
        return Err("empty serialized state".into());
    }
    let magic = &M::STATE_MAGIC[..];
    if bytes.len() < magic.len() || &bytes[..magic.len()] != magic {
        return Err(format!("not a {} FMU state (bad magic)", M::NAME));
    }
    let mut r = Reader::new(bytes);
    r.take(magic.len(), "magic")?;
    let version = r.u32("format version")?;
    if version != FORMAT_VERSION {
        return Err(format!("format version {version}, this FMU reads version {FORMAT_VERSION}"));
    }
    let guid = r.string("GUID")?;
    if guid != M::GUID {
        return Err(format!("state of another model description (GUID {guid}, this FMU {})", M::GUID));
    }
    let total = r.u64("size")?;
    if total != bytes.len() as u64 {
        return Err(format!("size field says {total} bytes, got {}", bytes.len()));
    }
    let body = &bytes[..bytes.len() - 8];
    let sum = u64::from_le_bytes(bytes[bytes.len() - 8..].try_into().unwrap_or_default());
    if checksum(body) != sum {
        return Err("checksum mismatch (corrupt state)".into());
    }
    let mut r = Reader { b: body, pos: r.pos };
    let phase = r.u32("phase")?;
    let phase = Phase::from_bit(phase).filter(|p| p.is_restorable()).ok_or_else(|| format!("invalid FMI state {phase:#x}"))?;
    let pv = r.u32("payload version")?;
    if pv != M::STATE_VERSION {
        return Err(format!("{} state payload version {pv}, this FMU reads version {}", M::NAME, M::STATE_VERSION));
    }
    let n = r.u64("payload size")?;
    if n > r.remaining() as u64 {
        return Err("truncated (payload)".into());
    }
    let payload = r.take(n as usize, "payload")?;
    if r.remaining() != 0 {
        return Err(format!("{} trailing bytes", r.remaining()));
    }
    Ok((phase, payload))
}

/// Reads the fields of an image in order; every read names what it reads in its error.
pub struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// A reader at the start of `b`.
    pub fn new(b: &'a [u8]) -> Reader<'a> {
        Reader { b, pos: 0 }
    }
    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.b.len() - self.pos
    }
    /// The next `n` bytes.
    pub fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        if self.remaining() < n {
            return Err(format!("truncated (while reading {what})"));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, what)?);
        Ok(a)
    }
    /// A byte.
    pub fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }
    /// A u32.
    pub fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    /// A u64.
    pub fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }
    /// An f64.
    pub fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }
    /// A string (u32 length, at most [`MAX_STRING`], + UTF-8).
    pub fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)? as usize;
        if n > MAX_STRING {
            return Err(format!("{what}: implausible length {n}"));
        }
        let s = self.take(n, what)?;
        String::from_utf8(s.to_vec()).map_err(|_| format!("{what}: not UTF-8"))
    }
}
