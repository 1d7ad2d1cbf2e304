//! Reading Python objects into the core's parameter types through their serde
//! derive, with every error naming its key path (`sled.mass_kg: missing`,
//! `controller.kp: must be a number, got 'fast'`).
//!
//! A small serde `Deserializer` over pyo3's `Bound<PyAny>` rather than the
//! `pythonize` crate: pythonize reads any truthy object as a bool (`"no"` would
//! enable cutting) and reports a wrong type without the value; this one
//! accepts exactly numbers for numbers, ints for integers, `True`/`False` for
//! flags, str for strings and names, dicts with str keys for sections, and
//! builds the path itself as the error unwinds (what `serde_path_to_error`
//! does), so there is no other dependency.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyString};
use serde::de::{self, DeserializeOwned, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;
use std::fmt;

/// A reading error: the key path (outermost first) and what is wrong.
#[derive(Debug)]
pub struct DeError {
    path: Vec<String>,
    message: String,
}

impl DeError {
    fn new(message: String) -> Self {
        DeError {
            path: Vec::new(),
            message,
        }
    }

    fn at(mut self, key: &str) -> Self {
        self.path.insert(0, key.to_string());
        self
    }

    /// `prefix` + path + `: ` + message (`prefix` like `axes.x.`; an empty path
    /// names the prefix itself).
    pub fn describe(&self, prefix: &str) -> String {
        let path = self.path.join(".");
        match (prefix.is_empty(), path.is_empty()) {
            (_, false) => format!("{prefix}{path}: {}", self.message),
            (false, true) => format!("{}: {}", prefix.trim_end_matches('.'), self.message),
            (true, true) => self.message.clone(),
        }
    }
}

impl fmt::Display for DeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe(""))
    }
}

impl std::error::Error for DeError {}

impl de::Error for DeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        DeError::new(msg.to_string())
    }

    fn missing_field(field: &'static str) -> Self {
        DeError::new("missing".into()).at(field)
    }

    fn unknown_field(field: &str, _expected: &'static [&'static str]) -> Self {
        DeError::new("unknown key".into()).at(field)
    }

    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        let quoted: Vec<String> = expected.iter().map(|e| format!("'{e}'")).collect();
        let options = match quoted.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => quoted.join(""),
        };
        DeError::new(format!("must be {options}, got '{variant}'"))
    }
}

/// `obj` read as `T`; errors are `ValueError`s whose path starts with `prefix`.
pub fn from_py<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, prefix: &str) -> PyResult<T> {
    T::deserialize(De(obj)).map_err(|e| PyValueError::new_err(e.describe(prefix)))
}

/// The deserializer at one Python object.
struct De<'a, 'py>(&'a Bound<'py, PyAny>);

/// A short `repr` of the object for messages.
fn shown(obj: &Bound<'_, PyAny>) -> String {
    let r = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    if r.chars().count() > 40 {
        format!("{}…", r.chars().take(40).collect::<String>())
    } else {
        r
    }
}

impl De<'_, '_> {
    fn wrong(&self, what: &str) -> DeError {
        DeError::new(format!("must be {what}, got {}", shown(self.0)))
    }

    /// An int (not a bool) as i128, saturated beyond its range.
    fn int(&self) -> Result<i128, DeError> {
        let o = self.0;
        if o.is_instance_of::<PyBool>() || !o.is_instance_of::<PyInt>() {
            return Err(self.wrong("an integer"));
        }
        match o.extract::<i128>() {
            Ok(v) => Ok(v),
            Err(_) => Ok(if o.lt(0).unwrap_or(false) {
                i128::MIN
            } else {
                i128::MAX
            }),
        }
    }

    fn int_in<T: TryFrom<i128>>(&self, lo: i128, hi: i128) -> Result<T, DeError> {
        let v = self.int()?;
        T::try_from(v)
            .map_err(|_| DeError::new(format!("must be in [{lo}, {hi}], got {}", shown(self.0))))
    }
}

impl<'de> de::Deserializer<'de> for De<'_, '_> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, _v: V) -> Result<V::Value, DeError> {
        Err(self.wrong("a parameter value"))
    }

    fn deserialize_f64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        // Range and finiteness are the validator's; a bool is not a number.
        if self.0.is_instance_of::<PyBool>() || self.0.is_instance_of::<PyString>() {
            return Err(self.wrong("a number"));
        }
        match self.0.extract::<f64>() {
            Ok(x) => v.visit_f64(x),
            Err(_) => Err(self.wrong("a number")),
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        self.deserialize_f64(v)
    }

    fn deserialize_i64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        v.visit_i64(self.int_in(i64::MIN as i128, i64::MAX as i128)?)
    }

    fn deserialize_i32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        v.visit_i32(self.int_in(i32::MIN as i128, i32::MAX as i128)?)
    }

    fn deserialize_u64<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        v.visit_u64(self.int_in(0, u64::MAX as i128)?)
    }

    fn deserialize_u32<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        v.visit_u32(self.int_in(0, u32::MAX as i128)?)
    }

    fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        match self.0.downcast::<PyBool>() {
            Ok(b) => v.visit_bool(b.is_true()),
            Err(_) => Err(self.wrong("true or false")),
        }
    }

    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        match self.0.downcast::<PyString>() {
            Ok(s) => v.visit_str(&s.to_cow().map_err(|_| self.wrong("a string"))?),
            Err(_) => Err(self.wrong("a string")),
        }
    }

    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        self.deserialize_str(v)
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        self.deserialize_str(v)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        match self.0.downcast::<PyString>() {
            Ok(s) => {
                let text = s.to_cow().map_err(|_| self.wrong("a string"))?;
                v.visit_enum(text.as_ref().into_deserializer())
            }
            Err(_) => Err(self.wrong("a string")),
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        let d = self
            .0
            .downcast::<PyDict>()
            .map_err(|_| self.wrong("a mapping"))?;
        let mut items = Vec::with_capacity(d.len());
        for (k, val) in d.iter() {
            let key = match k.downcast::<PyString>() {
                Ok(s) => s.to_string(),
                Err(_) => return Err(DeError::new(format!("key {} is not a string", shown(&k)))),
            };
            items.push((key, val));
        }
        v.visit_map(Map {
            items: items.into_iter(),
            value: None,
        })
    }

    /// A dict with str keys (`tools:`, keyed by tool number), as a section.
    fn deserialize_map<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        self.deserialize_struct("", &[], v)
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        if self.0.is_none() {
            v.visit_none()
        } else {
            v.visit_some(self)
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        v: V,
    ) -> Result<V::Value, DeError> {
        v.visit_newtype_struct(self)
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        v.visit_unit()
    }

    forward_to_deserialize_any! {
        i8 i16 i128 u8 u16 u128 char bytes byte_buf unit unit_struct seq tuple
        tuple_struct
    }
}

/// The items of one dict; errors from a value get its key prepended.
struct Map<'py, I: Iterator<Item = (String, Bound<'py, PyAny>)>> {
    items: I,
    value: Option<(String, Bound<'py, PyAny>)>,
}

impl<'de, 'py, I: Iterator<Item = (String, Bound<'py, PyAny>)>> de::MapAccess<'de> for Map<'py, I> {
    type Error = DeError;

    fn next_key_seed<K: de::DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, DeError> {
        match self.items.next() {
            None => Ok(None),
            Some((key, val)) => {
                let k = seed.deserialize(key.as_str().into_deserializer())?;
                self.value = Some((key, val));
                Ok(Some(k))
            }
        }
    }

    fn next_value_seed<V: de::DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> Result<V::Value, DeError> {
        let (key, val) = self
            .value
            .take()
            .ok_or_else(|| DeError::new("value without a key".into()))?;
        seed.deserialize(De(&val)).map_err(|e| e.at(&key))
    }
}
