//! The C ABI of the FMU binary: the `fmi3*` functions ([`fmi3`]) and the
//! `fmi2*` functions ([`fmi2`]) over one [`Instance`] type. Every entry point
//! catches panics (a panic never crosses into the importer: it becomes
//! `Fatal`) and checks its pointers; values are read and written through the
//! [`crate::model::Model`], which holds no FFI types.

pub mod fmi2;
pub mod fmi3;

use crate::config::FmuConfig;
use crate::model::Model;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// FMI status codes (the same numbers in FMI 2 and 3).
pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const ERROR: c_int = 3;
pub const FATAL: c_int = 4;

/// FMI 3 `fmi3LogMessageCallback`.
pub type Log3 = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);
/// FMI 2 `fmi2CallbackLogger` (variadic: the message is a printf format).
pub type Log2 =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// Where log messages go.
#[derive(Clone, Copy)]
pub enum Logger {
    V3(Option<Log3>, *mut c_void),
    V2(Option<Log2>, *mut c_void),
}

/// One FMU instance.
pub struct Instance {
    pub model: Model,
    pub name: CString,
    pub logger: Logger,
    pub logging_on: bool,
}

/// Bytes as a C string, interior NULs replaced.
fn cstring(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl Instance {
    /// Send `message` to the importer (errors always; others when logging is on).
    pub fn log(&self, status: c_int, message: &str) {
        log_to(self.logger, &self.name, self.logging_on, status, message);
    }

    /// `Ok(())` → OK; an error is logged and becomes `Error`.
    pub fn status<T>(&self, r: Result<T, crate::model::ModelError>) -> c_int {
        match r {
            Ok(_) => OK,
            Err(e) => {
                self.log(ERROR, &e.0);
                ERROR
            }
        }
    }
}

/// Log through `logger` (used before an instance exists, too).
pub fn log_to(logger: Logger, name: &CStr, logging_on: bool, status: c_int, message: &str) {
    if status < ERROR && !logging_on {
        return;
    }
    let category = match status {
        OK => c"logStatusOK",
        WARNING => c"logStatusWarning",
        ERROR => c"logStatusError",
        _ => c"logStatusFatal",
    };
    let msg = cstring(message);
    // SAFETY: the callbacks are the importer's, called with valid C strings
    // that live across the call, as FMI 2 / 3 specify.
    unsafe {
        match logger {
            Logger::V3(Some(f), env) => f(env, status, category.as_ptr(), msg.as_ptr()),
            Logger::V2(Some(f), env) => f(
                env,
                name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            ),
            _ => {}
        }
    }
}

/// Run `f`, turning a panic into `FATAL`.
pub fn guard(f: impl FnOnce() -> c_int) -> c_int {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(FATAL)
}

/// Run `f` on the instance behind the FMI handle `ptr` (`ERROR` for a null
/// handle), panics caught. The handle is the importer's, live by the FMI
/// contract of every entry point that calls this.
fn with(ptr: *mut c_void, f: impl FnOnce(&mut Instance) -> c_int) -> c_int {
    // SAFETY: null or a live handle of `into_handle` (the FMI contract).
    guard(|| match unsafe { instance(ptr) } {
        Some(i) => f(i),
        None => ERROR,
    })
}

/// The instance behind an FMI handle, or `None` for a null handle.
///
/// # Safety
/// `ptr` must be null or a handle returned by this library's instantiate
/// functions and not yet freed.
pub unsafe fn instance<'a>(ptr: *mut c_void) -> Option<&'a mut Instance> {
    // SAFETY: see the function's contract.
    unsafe { ptr.cast::<Instance>().as_mut() }
}

/// A C string argument as `&str` (`None` for null or non-UTF-8).
///
/// # Safety
/// `p` must be null or point to a NUL-terminated string.
pub unsafe fn text<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null and NUL-terminated by the caller's contract.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// Read `resources/minimill.txt` from `dir` and check it carries `token`.
pub fn load(dir: &Path, token: &str) -> Result<FmuConfig, String> {
    let path = dir.join("minimill.txt");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let cfg = FmuConfig::from_text(&text).map_err(|e| e.to_string())?;
    let expect = cfg.token();
    if token != expect {
        return Err(format!(
            "instantiation token {token} does not match the resources' {expect} (the FMU was altered)"
        ));
    }
    Ok(cfg)
}

/// `f(model, i, vrs[i])` for each of the `n` references; the first failure
/// is logged and stops.
///
/// # Safety
/// `vrs` must point to `n` elements (or `n == 0`); `values_null` says whether
/// the caller's value array is null.
unsafe fn each(
    inst: &mut Instance,
    vrs: *const u32,
    n: usize,
    values_null: bool,
    mut f: impl FnMut(&mut Model, usize, u32) -> Result<(), crate::model::ModelError>,
) -> c_int {
    if n == 0 {
        return OK;
    }
    if vrs.is_null() || values_null {
        inst.log(ERROR, "null value-reference or value array");
        return ERROR;
    }
    // SAFETY: `vrs` holds `n` elements by the caller's contract.
    let vrs = unsafe { std::slice::from_raw_parts(vrs, n) };
    for (k, vr) in vrs.iter().enumerate() {
        if let Err(e) = f(&mut inst.model, k, *vr) {
            inst.log(ERROR, &e.0);
            return ERROR;
        }
    }
    OK
}

/// `values[i] = get(vrs[i])` for each reference; the first failure stops.
///
/// # Safety
/// `vrs` and `values` must point to `n` elements (or `n == 0`).
pub unsafe fn get_many<T: Copy>(
    inst: &mut Instance,
    vrs: *const u32,
    n: usize,
    values: *mut T,
    get: impl Fn(&mut Model, u32) -> Result<T, crate::model::ModelError>,
) -> c_int {
    // SAFETY: `values` holds `n` elements by the caller's contract.
    unsafe {
        each(inst, vrs, n, values.is_null(), |m, k, vr| {
            *values.add(k) = get(m, vr)?;
            Ok(())
        })
    }
}

/// `set(vrs[i], values[i])` for each reference; the first failure stops.
///
/// # Safety
/// `vrs` and `values` must point to `n` elements (or `n == 0`).
pub unsafe fn set_many<T: Copy>(
    inst: &mut Instance,
    vrs: *const u32,
    n: usize,
    values: *const T,
    set: impl Fn(&mut Model, u32, T) -> Result<(), crate::model::ModelError>,
) -> c_int {
    // SAFETY: `values` holds `n` elements by the caller's contract.
    unsafe {
        each(inst, vrs, n, values.is_null(), |m, k, vr| {
            set(m, vr, *values.add(k))
        })
    }
}

/// FMI 3 array functions take `nValues` beside `nValueReferences`; every
/// variable here is a scalar, so the two must agree.
pub fn scalars(inst: &Instance, function: &str, n_vrs: usize, n_values: usize) -> bool {
    if n_vrs != n_values {
        inst.log(
            ERROR,
            &format!("{function}: nValues ({n_values}) must equal nValueReferences ({n_vrs}): scalars only"),
        );
    }
    n_vrs == n_values
}

/// Box the instance and hand out its handle.
pub fn into_handle(inst: Instance) -> *mut c_void {
    Box::into_raw(Box::new(inst)).cast()
}

/// Free a handle made by [`into_handle`].
///
/// # Safety
/// `ptr` must be null or a live handle of [`into_handle`]; it is invalid afterwards.
pub unsafe fn free_handle(ptr: *mut c_void) {
    if !ptr.is_null() {
        // SAFETY: made by `Box::into_raw` in `into_handle`.
        drop(unsafe { Box::from_raw(ptr.cast::<Instance>()) });
    }
}

/// A saved model state (FMI `FMUState`).
///
/// # Safety
/// `state` must be null or point to a writable `*mut c_void` that is null or
/// a state made by this function.
pub unsafe fn save_state(inst: &Instance, state: *mut *mut c_void) -> c_int {
    if state.is_null() {
        inst.log(ERROR, "null FMUState pointer");
        return ERROR;
    }
    // SAFETY: `state` is writable by the contract.
    let slot = unsafe { &mut *state };
    if slot.is_null() {
        *slot = Box::into_raw(Box::new(inst.model.clone())).cast();
    } else {
        // SAFETY: a non-null slot holds a state made here.
        unsafe { *slot.cast::<Model>() = inst.model.clone() };
    }
    OK
}

/// Restore a state made by [`save_state`].
///
/// # Safety
/// `state` must be null or a live state of [`save_state`].
pub unsafe fn restore_state(inst: &mut Instance, state: *mut c_void) -> c_int {
    // SAFETY: by the contract.
    match unsafe { state.cast::<Model>().as_ref() } {
        Some(m) => {
            inst.model = m.clone();
            OK
        }
        None => {
            inst.log(ERROR, "null FMUState");
            ERROR
        }
    }
}

/// Free a state made by [`save_state`] and null the caller's pointer.
///
/// # Safety
/// `state` must be null or point to null or a live state of [`save_state`].
pub unsafe fn free_state(state: *mut *mut c_void) -> c_int {
    if let Some(slot) = unsafe { state.as_mut() } {
        if !slot.is_null() {
            // SAFETY: made by `Box::into_raw` in `save_state`.
            drop(unsafe { Box::from_raw(slot.cast::<Model>()) });
            *slot = std::ptr::null_mut();
        }
    }
    OK
}
