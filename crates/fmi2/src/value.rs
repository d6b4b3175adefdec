//! The importer's arrays and the four value types: one generic getter and one generic setter
//! ([`crate::bodies::get`], [`crate::bodies::set`], [`crate::Instance::get`],
//! [`crate::Instance::set`]) serve `fmi2Get/SetReal`, `Integer`, `Boolean` and `String` through the
//! small trait [`FmiValue`].
use std::ffi::{CStr, CString};
use std::marker::PhantomData;

use crate::types::*;
use crate::{Context, FmuModel, Instance};

/// Input array of `n` elements (NULL allowed when `n == 0`).
pub(crate) unsafe fn slice_in<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("`{what}` is NULL with {n} elements"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) || !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(format!("`{what}`: bad array ({n} elements)"));
    }
    // SAFETY: non-NULL, aligned, and the importer guarantees n readable elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Output array of `n` elements (NULL allowed when `n == 0`).
pub(crate) unsafe fn slice_out<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("`{what}` is NULL with {n} elements"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) || !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(format!("`{what}`: bad array ({n} elements)"));
    }
    // SAFETY: non-NULL, aligned, and the importer guarantees n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// The importer's NUL-terminated UTF-8 string.
pub(crate) unsafe fn c_string(p: fmi2String, what: &str) -> Result<String, String> {
    if p.is_null() {
        return Err(format!("`{what}` is NULL"));
    }
    // SAFETY: a NUL-terminated string from the importer.
    unsafe { CStr::from_ptr(p) }.to_str().map(str::to_owned).map_err(|_| format!("`{what}` is not UTF-8"))
}

/// An importer's input array, checked (NULL with `n > 0`, alignment, size) when read: the
/// functions a model does not support report that before anything about their arguments.
pub struct InArray<'a, T> {
    ptr: *const T,
    n: usize,
    what: &'static str,
    _life: PhantomData<&'a [T]>,
}

impl<'a, T> InArray<'a, T> {
    /// # Safety
    /// `ptr` is NULL or points to `n` readable, initialised `T` that stay valid for `'a`.
    pub unsafe fn new(ptr: *const T, n: usize, what: &'static str) -> InArray<'a, T> {
        InArray { ptr, n, what, _life: PhantomData }
    }
    /// The number of elements the importer says the array has.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Whether `len() == 0`.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The elements, or the error naming the array.
    pub fn get(&self) -> Result<&'a [T], String> {
        // SAFETY: the contract of `new`.
        unsafe { slice_in(self.ptr, self.n, self.what) }
    }
}

/// An importer's output array, checked when taken (see [`InArray`]).
pub struct OutArray<'a, T> {
    ptr: *mut T,
    n: usize,
    what: &'static str,
    _life: PhantomData<&'a mut [T]>,
}

impl<'a, T> OutArray<'a, T> {
    /// # Safety
    /// `ptr` is NULL or points to `n` writable `T` that stay valid, and are not otherwise
    /// accessed, for `'a`.
    pub unsafe fn new(ptr: *mut T, n: usize, what: &'static str) -> OutArray<'a, T> {
        OutArray { ptr, n, what, _life: PhantomData }
    }
    /// The number of elements the importer says the array has.
    pub fn len(&self) -> usize {
        self.n
    }
    /// Whether `len() == 0`.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The elements, or the error naming the array.
    pub fn get(self) -> Result<&'a mut [T], String> {
        // SAFETY: the contract of `new`; `self` is consumed, so the slice is taken once.
        unsafe { slice_out(self.ptr, self.n, self.what) }
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for i32 {}
    impl Sealed for bool {}
    impl Sealed for String {}
}

/// One of the four FMI value types, by its Rust type (`f64`, `i32`, `bool`, `String`): which
/// model callback gets and sets it, and how it crosses the C boundary (`fmi2Boolean` is an
/// `int`, `fmi2String` a pointer to a NUL-terminated string).
pub trait FmiValue: Sized + sealed::Sealed {
    /// The element type of the importer's arrays.
    type C: Copy;
    /// The getter's name (for messages).
    const GET: &'static str;
    /// The setter's name (for messages).
    const SET: &'static str;
    /// The model's getter of this type.
    fn model_get<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], out: &mut [Self]) -> Result<(), String>;
    /// The model's setter of this type.
    fn model_set<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], v: &[Self]) -> Result<(), String>;
    /// Get into the importer's array.
    #[doc(hidden)]
    fn get_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], out: &mut [Self::C]) -> Result<fmi2Status, String>;
    /// Set from the importer's array.
    ///
    /// # Safety
    /// The elements are the importer's values (for strings: NULL or NUL-terminated strings).
    #[doc(hidden)]
    unsafe fn set_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], v: &[Self::C]) -> Result<fmi2Status, String>;
}

impl FmiValue for f64 {
    type C = fmi2Real;
    const GET: &'static str = "fmi2GetReal";
    const SET: &'static str = "fmi2SetReal";
    fn model_get<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], out: &mut [f64]) -> Result<(), String> {
        m.get_real(cx, vr, out)
    }
    fn model_set<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], v: &[f64]) -> Result<(), String> {
        m.set_real(cx, vr, v)
    }
    fn get_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], out: &mut [f64]) -> Result<fmi2Status, String> {
        inst.get(vr, out)
    }
    unsafe fn set_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], v: &[f64]) -> Result<fmi2Status, String> {
        inst.set(vr, v)
    }
}

impl FmiValue for i32 {
    type C = fmi2Integer;
    const GET: &'static str = "fmi2GetInteger";
    const SET: &'static str = "fmi2SetInteger";
    fn model_get<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], out: &mut [i32]) -> Result<(), String> {
        m.get_integer(cx, vr, out)
    }
    fn model_set<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], v: &[i32]) -> Result<(), String> {
        m.set_integer(cx, vr, v)
    }
    fn get_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], out: &mut [i32]) -> Result<fmi2Status, String> {
        inst.get(vr, out)
    }
    unsafe fn set_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], v: &[i32]) -> Result<fmi2Status, String> {
        inst.set(vr, v)
    }
}

impl FmiValue for bool {
    type C = fmi2Boolean;
    const GET: &'static str = "fmi2GetBoolean";
    const SET: &'static str = "fmi2SetBoolean";
    fn model_get<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], out: &mut [bool]) -> Result<(), String> {
        m.get_boolean(cx, vr, out)
    }
    fn model_set<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], v: &[bool]) -> Result<(), String> {
        m.set_boolean(cx, vr, v)
    }
    fn get_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], out: &mut [fmi2Boolean]) -> Result<fmi2Status, String> {
        let mut b = inst.take_bools(vr.len());
        let r = inst.get(vr, &mut b);
        if r.is_ok() {
            for (o, &x) in out.iter_mut().zip(&b) {
                *o = x as fmi2Boolean;
            }
        }
        inst.put_bools(b);
        r
    }
    unsafe fn set_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], v: &[fmi2Boolean]) -> Result<fmi2Status, String> {
        let mut b = inst.take_bools(v.len());
        for (o, &x) in b.iter_mut().zip(v) {
            *o = x != 0;
        }
        let r = inst.set(vr, &b);
        inst.put_bools(b);
        r
    }
}

impl FmiValue for String {
    type C = fmi2String;
    const GET: &'static str = "fmi2GetString";
    const SET: &'static str = "fmi2SetString";
    fn model_get<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], out: &mut [String]) -> Result<(), String> {
        m.get_string(cx, vr, out)
    }
    fn model_set<M: FmuModel>(m: &mut M, cx: &Context, vr: &[u32], v: &[String]) -> Result<(), String> {
        m.set_string(cx, vr, v)
    }
    /// The pointers stay valid until the next `fmi2GetString` on this instance.
    fn get_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], out: &mut [fmi2String]) -> Result<fmi2Status, String> {
        let mut values = vec![String::new(); vr.len()];
        let s = inst.get(vr, &mut values)?;
        let mut strings = Vec::with_capacity(values.len());
        for v in values {
            strings.push(CString::new(v).map_err(|_| "string contains NUL".to_string())?);
        }
        for (o, c) in out.iter_mut().zip(&strings) {
            *o = c.as_ptr();
        }
        inst.keep_strings(strings);
        Ok(s)
    }
    unsafe fn set_c<M: FmuModel>(inst: &mut Instance<M>, vr: &[u32], v: &[fmi2String]) -> Result<fmi2Status, String> {
        let mut s = Vec::with_capacity(v.len());
        for &p in v {
            s.push(unsafe { c_string(p, "value[i]") }?);
        }
        inst.set(vr, &s)
    }
}
