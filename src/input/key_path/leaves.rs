//! A value's leaves: every part that has no parts of its own, with its key path and its RON
//! text, in the order serde writes them. An enum's variant, `None` or `Some`, and a list's
//! length are leaves at the path of the enum, option or list, so two values whose leaves agree
//! are written alike.

use super::Step;
use serde::ser::{self, Serialize, Serializer};

/// The leaves of `value` as `(path, text)`, in the order they are written; parts at the same
/// path (a variant and its single value) share one entry, their texts joined by a space.
pub(super) fn leaves<T: Serialize + ?Sized>(value: &T) -> Result<Vec<(Vec<Step>, String)>, ron::Error> {
    let mut leaves = Leaves::default();
    value.serialize(&mut leaves)?;
    Ok(leaves.found)
}

#[derive(Default)]
struct Leaves {
    path: Vec<Step>,
    found: Vec<(Vec<Step>, String)>,
}

impl Leaves {
    fn leaf(&mut self, text: String) {
        match self.found.last_mut() {
            Some((path, last)) if *path == self.path => {
                last.push(' ');
                last.push_str(&text);
            }
            _ => self.found.push((self.path.clone(), text)),
        }
    }

    fn written<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), ron::Error> {
        let text = ron::to_string(value)?;
        self.leaf(text);
        Ok(())
    }

    fn within<T: Serialize + ?Sized>(&mut self, step: Step, value: &T) -> Result<(), ron::Error> {
        self.path.push(step);
        let result = value.serialize(&mut *self);
        self.path.pop();
        result
    }

    fn parts(&mut self) -> Parts<'_> {
        Parts {
            leaves: self,
            index: 0,
            key: None,
        }
    }
}

/// Primitive methods: the value is a leaf.
macro_rules! leaf_methods {
    ($($method:ident: $t:ty;)*) => {$(
        fn $method(self, v: $t) -> Result<(), ron::Error> {
            self.written(&v)
        }
    )*};
}

impl<'a> Serializer for &'a mut Leaves {
    type Ok = ();
    type Error = ron::Error;
    type SerializeSeq = Parts<'a>;
    type SerializeTuple = Parts<'a>;
    type SerializeTupleStruct = Parts<'a>;
    type SerializeTupleVariant = Parts<'a>;
    type SerializeMap = Parts<'a>;
    type SerializeStruct = Parts<'a>;
    type SerializeStructVariant = Parts<'a>;

    leaf_methods! {
        serialize_bool: bool;
        serialize_i8: i8;
        serialize_i16: i16;
        serialize_i32: i32;
        serialize_i64: i64;
        serialize_i128: i128;
        serialize_u8: u8;
        serialize_u16: u16;
        serialize_u32: u32;
        serialize_u64: u64;
        serialize_u128: u128;
        serialize_f32: f32;
        serialize_f64: f64;
        serialize_char: char;
        serialize_str: &str;
        serialize_bytes: &[u8];
    }

    fn serialize_none(self) -> Result<(), ron::Error> {
        self.leaf("None".into());
        Ok(())
    }

    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), ron::Error> {
        self.leaf("Some".into());
        value.serialize(self)
    }

    fn serialize_unit(self) -> Result<(), ron::Error> {
        self.leaf("()".into());
        Ok(())
    }

    fn serialize_unit_struct(self, name: &'static str) -> Result<(), ron::Error> {
        self.leaf(name.into());
        Ok(())
    }

    fn serialize_unit_variant(self, _: &'static str, _: u32, variant: &'static str) -> Result<(), ron::Error> {
        self.leaf(variant.into());
        Ok(())
    }

    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, value: &T) -> Result<(), ron::Error> {
        value.serialize(self)
    }

    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), ron::Error> {
        self.leaf(variant.into());
        value.serialize(self)
    }

    fn serialize_seq(self, len: Option<usize>) -> Result<Parts<'a>, ron::Error> {
        self.leaf(len.map_or("a list".into(), |n| format!("a list of {n}")));
        Ok(self.parts())
    }

    fn serialize_tuple(self, _: usize) -> Result<Parts<'a>, ron::Error> {
        Ok(self.parts())
    }

    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Parts<'a>, ron::Error> {
        Ok(self.parts())
    }

    fn serialize_tuple_variant(self, _: &'static str, _: u32, variant: &'static str, _: usize) -> Result<Parts<'a>, ron::Error> {
        self.leaf(variant.into());
        Ok(self.parts())
    }

    fn serialize_map(self, _: Option<usize>) -> Result<Parts<'a>, ron::Error> {
        self.leaf("a map".into());
        Ok(self.parts())
    }

    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Parts<'a>, ron::Error> {
        Ok(self.parts())
    }

    fn serialize_struct_variant(self, _: &'static str, _: u32, variant: &'static str, _: usize) -> Result<Parts<'a>, ron::Error> {
        self.leaf(variant.into());
        Ok(self.parts())
    }
}

/// The parts of a list, tuple, map or struct, each at its step below the part's path.
struct Parts<'a> {
    leaves: &'a mut Leaves,
    /// The next element's index.
    index: usize,
    /// The name of the map entry whose value comes next.
    key: Option<String>,
}

impl Parts<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), ron::Error> {
        let step = Step::Index(self.index);
        self.index += 1;
        self.leaves.within(step, value)
    }
}

/// The element-wise compound serializers.
macro_rules! element_parts {
    ($($trait:ident :: $method:ident;)*) => {$(
        impl ser::$trait for Parts<'_> {
            type Ok = ();
            type Error = ron::Error;

            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), ron::Error> {
                self.element(value)
            }

            fn end(self) -> Result<(), ron::Error> {
                Ok(())
            }
        }
    )*};
}

element_parts! {
    SerializeSeq::serialize_element;
    SerializeTuple::serialize_element;
    SerializeTupleStruct::serialize_field;
    SerializeTupleVariant::serialize_field;
}

impl ser::SerializeMap for Parts<'_> {
    type Ok = ();
    type Error = ron::Error;

    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), ron::Error> {
        let text = ron::to_string(key)?;
        self.key = Some(ron::from_str::<String>(&text).unwrap_or(text));
        Ok(())
    }

    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), ron::Error> {
        let name = self.key.take().unwrap_or_default();
        self.leaves.within(Step::Field(name), value)
    }

    fn end(self) -> Result<(), ron::Error> {
        Ok(())
    }
}

/// The named-field compound serializers.
macro_rules! field_parts {
    ($($trait:ident;)*) => {$(
        impl ser::$trait for Parts<'_> {
            type Ok = ();
            type Error = ron::Error;

            fn serialize_field<T: Serialize + ?Sized>(&mut self, name: &'static str, value: &T) -> Result<(), ron::Error> {
                self.leaves.within(Step::Field(name.to_string()), value)
            }

            fn end(self) -> Result<(), ron::Error> {
                Ok(())
            }
        }
    )*};
}

field_parts! {
    SerializeStruct;
    SerializeStructVariant;
}
