//! FMI 2.0 co-simulation entry points (`fmi2Functions.h`), over the same
//! model as FMI 3. The safety contract of every function is the FMI 2.0
//! standard's.
#![allow(clippy::missing_safety_doc)]

use super::*;
use crate::model::Model;
use std::ffi::{c_char, c_int, c_void};
use std::path::PathBuf;

/// `fmi2CallbackFunctions`: only the logger and its environment are used.
#[repr(C)]
pub struct Callbacks {
    logger: Option<Log2>,
    allocate: *mut c_void,
    free: *mut c_void,
    step_finished: *mut c_void,
    environment: *mut c_void,
}

const CO_SIMULATION: c_int = 1;
/// `fmi2LastSuccessfulTime` of `fmi2StatusKind`.
const LAST_SUCCESSFUL_TIME: c_int = 2;

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `file:///a/b%20c/` → `/a/b c/` (FMI 2 hands the resources over as a URI).
fn uri_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    // file:///p, file://localhost/p and file:/p all name /p.
    let rest = rest
        .strip_prefix("//localhost")
        .or_else(|| rest.strip_prefix("//"))
        .unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' && k + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[k + 1..k + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const Callbacks,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `functions` is null or the importer's callback struct.
        let (cb, env) = unsafe { functions.as_ref() }
            .map_or((None, std::ptr::null_mut()), |f| (f.logger, f.environment));
        let logger = Logger::V2(cb, env);
        let name = cstring(unsafe { text(instance_name) }.unwrap_or("minimill"));
        let fail = |m: &str| {
            log_to(logger, &name, true, ERROR, m);
            std::ptr::null_mut()
        };
        if fmu_type != CO_SIMULATION {
            return fail("fmi2Instantiate: this FMU offers co-simulation only");
        }
        let Some(guid) = (unsafe { text(guid) }) else {
            return fail("fmi2Instantiate: no GUID");
        };
        let Some(dir) = unsafe { text(resource_location) }.and_then(uri_path) else {
            return fail("fmi2Instantiate: the resource location must be a file: URI");
        };
        match load(&dir, guid) {
            Ok(cfg) => into_handle(Instance {
                model: Model::new(cfg),
                name: name.clone(),
                logger,
                logging_on: logging_on != 0,
            }),
            Err(e) => fail(&e),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    let _ = catch_unwind(|| unsafe { free_handle(c) });
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> c_int {
    with(c, |i| {
        i.logging_on = logging_on != 0;
        OK
    })
}

/// The start time; the model's axes are built at `fmi2EnterInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> c_int {
    with(c, |i| {
        i.model.set_start_time(start_time);
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
    with(c, |i| {
        let t0 = i.model.time();
        let r = i.model.initialize(t0);
        i.status(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
    with(c, |i| {
        let r = i.model.exit_initialization();
        i.status(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
    with(c, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
    with(c, |i| {
        i.model.reset();
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *mut f64,
) -> c_int {
    with(c, |i| unsafe {
        get_many(i, vrs, n, values, Model::get_f64)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *const f64,
) -> c_int {
    with(c, |i| unsafe {
        set_many(i, vrs, n, values, Model::set_f64)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vrs: *const u32,
    n: usize,
    values: *mut c_int,
) -> c_int {
    with(c, |i| unsafe {
        get_many(i, vrs, n, values, Model::get_i32)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    _current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: c_int,
) -> c_int {
    with(c, |i| {
        let r = i.model.do_step(communication_step_size);
        i.status(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    with(c, |i| {
        // SAFETY: `value` is null or the importer's.
        match (kind, unsafe { value.as_mut() }) {
            (LAST_SUCCESSFUL_TIME, Some(v)) => {
                *v = i.model.time();
                OK
            }
            _ => {
                i.log(
                    ERROR,
                    "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available",
                );
                ERROR
            }
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    with(c, |i| unsafe { save_state(i, state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> c_int {
    with(c, |i| unsafe { restore_state(i, state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    with(c, |_| unsafe { free_state(state) })
}

/// FMI 2.0 functions this co-simulation FMU does not offer: each logs and
/// returns `fmi2Error`. All take the instance first.
macro_rules! unsupported {
    ($($name:ident),* $(,)?) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut c_void) -> c_int {
            with(c, |i| {
                i.log(ERROR, concat!(stringify!($name), " is not supported by this FMU"));
                ERROR
            })
        }
    )*};
}

unsupported!(
    fmi2GetBoolean,
    fmi2GetString,
    fmi2SetInteger,
    fmi2SetBoolean,
    fmi2SetString,
    fmi2SerializedFMUstateSize,
    fmi2SerializeFMUstate,
    fmi2DeSerializeFMUstate,
    fmi2GetDirectionalDerivative,
    fmi2SetRealInputDerivatives,
    fmi2GetRealOutputDerivatives,
    fmi2CancelStep,
    fmi2GetStatus,
    fmi2GetIntegerStatus,
    fmi2GetBooleanStatus,
    fmi2GetStringStatus,
);

#[cfg(test)]
mod tests {
    use super::uri_path;
    use std::path::PathBuf;

    #[test]
    fn resource_uris() {
        assert_eq!(
            uri_path("file:///tmp/a%20b/resources/"),
            Some(PathBuf::from("/tmp/a b/resources/"))
        );
        assert_eq!(uri_path("file:/tmp/r"), Some(PathBuf::from("/tmp/r")));
        assert_eq!(
            uri_path("file://localhost/tmp/r"),
            Some(PathBuf::from("/tmp/r"))
        );
        assert_eq!(uri_path("/tmp/r"), None);
    }
}
