//! FMI 3.0 co-simulation entry points (`fmi3Functions.h`). The safety
//! contract of every function is the FMI 3.0 standard's: the importer passes
//! a live instance handle and arrays of the stated lengths.
#![allow(clippy::missing_safety_doc)]

use super::*;
use crate::model::Model;
use std::ffi::{c_char, c_int, c_void};
use std::path::PathBuf;

/// `fmi3GetVersion`: the FMI version of the header this binary implements.
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: *mut c_void,
    logging_on: bool,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> c_int {
    guard(|| match unsafe { super::instance(instance) } {
        Some(i) => {
            i.logging_on = logging_on;
            OK
        }
        None => ERROR,
    })
}

#[no_mangle]
#[allow(clippy::too_many_arguments)] // the FMI 3.0 signature
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const u32,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<Log3>,
    _intermediate_update: *mut c_void,
) -> *mut c_void {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let logger = Logger::V3(log_message, instance_environment);
        let name = cstring(unsafe { text(instance_name) }.unwrap_or("minimill"));
        let fail = |m: &str| {
            log_to(logger, &name, true, ERROR, m);
            std::ptr::null_mut()
        };
        let Some(token) = (unsafe { text(instantiation_token) }) else {
            return fail("fmi3InstantiateCoSimulation: no instantiation token");
        };
        let Some(dir) = (unsafe { text(resource_path) }) else {
            return fail("fmi3InstantiateCoSimulation: no resource path (the FMU's resources/ holds the machine)");
        };
        match load(&PathBuf::from(dir), token) {
            Ok(cfg) => into_handle(Instance {
                model: Model::new(cfg),
                name: name.clone(),
                logger,
                logging_on,
            }),
            Err(e) => fail(&e),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// Model exchange is not offered (the description declares co-simulation only).
#[no_mangle]
pub extern "C" fn fmi3InstantiateModelExchange() -> *mut c_void {
    std::ptr::null_mut()
}

/// Scheduled execution is not offered.
#[no_mangle]
pub extern "C" fn fmi3InstantiateScheduledExecution() -> *mut c_void {
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    let _ = catch_unwind(|| unsafe { free_handle(instance) });
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> c_int {
    with(instance, |i| {
        let r = i.model.initialize(start_time);
        i.status(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: *mut c_void) -> c_int {
    with(instance, |i| {
        let r = i.model.exit_initialization();
        i.status(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: *mut c_void) -> c_int {
    with(instance, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: *mut c_void) -> c_int {
    with(instance, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> c_int {
    with(instance, |i| {
        i.model.reset();
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values: *mut f64,
    n_values: usize,
) -> c_int {
    with(instance, |i| {
        if !scalars(i, "fmi3GetFloat64", n_vrs, n_values) {
            return ERROR;
        }
        unsafe { get_many(i, vrs, n_vrs, values, Model::get_f64) }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values: *const f64,
    n_values: usize,
) -> c_int {
    with(instance, |i| {
        if !scalars(i, "fmi3SetFloat64", n_vrs, n_values) {
            return ERROR;
        }
        unsafe { set_many(i, vrs, n_vrs, values, Model::set_f64) }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt32(
    instance: *mut c_void,
    vrs: *const u32,
    n_vrs: usize,
    values: *mut i32,
    n_values: usize,
) -> c_int {
    with(instance, |i| {
        if !scalars(i, "fmi3GetInt32", n_vrs, n_values) {
            return ERROR;
        }
        unsafe { get_many(i, vrs, n_vrs, values, Model::get_i32) }
    })
}

#[no_mangle]
#[allow(clippy::too_many_arguments)] // the FMI 3.0 signature
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    _current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    with(instance, |i| {
        let r = i.model.do_step(communication_step_size);
        // SAFETY: the out-pointers are the importer's (null-checked).
        unsafe {
            for p in [event_handling_needed, terminate_simulation, early_return] {
                if let Some(b) = p.as_mut() {
                    *b = false;
                }
            }
            if let Some(t) = last_successful_time.as_mut() {
                *t = i.model.time();
            }
        }
        i.status(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: *mut c_void, state: *mut *mut c_void) -> c_int {
    with(instance, |i| unsafe { save_state(i, state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: *mut c_void, state: *mut c_void) -> c_int {
    with(instance, |i| unsafe { restore_state(i, state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: *mut c_void, state: *mut *mut c_void) -> c_int {
    with(instance, |_| unsafe { free_state(state) })
}

/// Entry points of the FMI 3.0 API this co-simulation FMU does not offer
/// (other types, clocks, model exchange, serialization, derivatives): each
/// logs and returns `fmi3Error`. All take the instance first.
macro_rules! unsupported {
    ($($name:ident),* $(,)?) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: *mut c_void) -> c_int {
            with(instance, |i| {
                i.log(ERROR, concat!(stringify!($name), " is not supported by this FMU"));
                ERROR
            })
        }
    )*};
}

unsupported!(
    fmi3EnterEventMode,
    fmi3GetFloat32,
    fmi3GetInt8,
    fmi3GetUInt8,
    fmi3GetInt16,
    fmi3GetUInt16,
    fmi3GetUInt32,
    fmi3GetInt64,
    fmi3GetUInt64,
    fmi3GetBoolean,
    fmi3GetString,
    fmi3GetBinary,
    fmi3GetClock,
    fmi3SetFloat32,
    fmi3SetInt8,
    fmi3SetUInt8,
    fmi3SetInt16,
    fmi3SetUInt16,
    fmi3SetInt32,
    fmi3SetUInt32,
    fmi3SetInt64,
    fmi3SetUInt64,
    fmi3SetBoolean,
    fmi3SetString,
    fmi3SetBinary,
    fmi3SetClock,
    fmi3GetNumberOfVariableDependencies,
    fmi3GetVariableDependencies,
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState,
    fmi3GetDirectionalDerivative,
    fmi3GetAdjointDerivative,
    fmi3EnterConfigurationMode,
    fmi3ExitConfigurationMode,
    fmi3GetIntervalDecimal,
    fmi3GetIntervalFraction,
    fmi3GetShiftDecimal,
    fmi3GetShiftFraction,
    fmi3SetIntervalDecimal,
    fmi3SetIntervalFraction,
    fmi3SetShiftDecimal,
    fmi3SetShiftFraction,
    fmi3EvaluateDiscreteStates,
    fmi3UpdateDiscreteStates,
    fmi3EnterContinuousTimeMode,
    fmi3CompletedIntegratorStep,
    fmi3SetTime,
    fmi3SetContinuousStates,
    fmi3GetContinuousStateDerivatives,
    fmi3GetEventIndicators,
    fmi3GetContinuousStates,
    fmi3GetNominalsOfContinuousStates,
    fmi3GetNumberOfEventIndicators,
    fmi3GetNumberOfContinuousStates,
    fmi3GetOutputDerivatives,
    fmi3ActivateModelPartition,
);
